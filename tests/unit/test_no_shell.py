"""Nothing read from a file reaches a shell (issue 15, item 4).

``mpc.jit_flags`` once reached CasADi's ``"shell"`` compiler: ``-O1 ; touch FILE ;`` in a
configuration file created FILE. The flags are now a checked allow-list and the compiler runs
from an argument list. Tests: injected flags fail with one line and create nothing (in-process
and through the CLI), allowed flags still compile, and no module of the package runs a shell.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

from avp_sumo.config import load_config
from avp_sumo.control.config import ALLOWED_JIT_FLAGS, MpcConfig, check_jit_flags
from avp_sumo.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"


def _injections(target: Path) -> list[str]:
    t = str(target)
    return [f"-O1 ; touch {t} ;", f"-O1 && touch {t}", f"$(touch {t})", f"`touch {t}`", f"-O1 | touch {t}",
            f"-O1 -o {t}", f"-fplugin={t}", f"@{t}", "-B /tmp", "-wrapper touch,x"]


@pytest.mark.parametrize("k", range(10))
def test_injected_flag_is_a_config_error_and_creates_nothing(tmp_path: Path, k: int) -> None:
    target = tmp_path / "pwned"
    flags = _injections(target)[k]
    with pytest.raises(ConfigError) as ei:
        MpcConfig(jit_flags=flags)
    msg = str(ei.value)
    assert "\n" not in msg and "jit_flags" in msg and "not allowed" in msg
    toml = tmp_path / "bad.toml"
    toml.write_text(f"[mpc]\njit_flags = '{flags}'\n", encoding="utf-8")  # a TOML literal string
    with pytest.raises(ConfigError) as ei:
        load_config(toml)
    assert str(ei.value).startswith(str(toml)) and "\n" not in str(ei.value)
    assert not target.exists()


def test_allowed_flags_pass_and_split() -> None:
    assert check_jit_flags("  -O2   -march=native ") == ("-O2", "-march=native")
    assert check_jit_flags("") == ()
    for f in ALLOWED_JIT_FLAGS:
        MpcConfig(jit_flags=f)


def test_cli_refuses_an_injected_flag_before_sumo_starts(tmp_path: Path) -> None:
    """The CLI run with a poisoned config: exit 2, one line, no file created, no run output."""
    target = tmp_path / "pwned"
    toml = tmp_path / "bad.toml"
    toml.write_text(f'[mpc]\njit_flags = "-O1 ; touch {target} ;"\n', encoding="utf-8")
    out = tmp_path / "out"
    env = {**os.environ, "AVP_SUMO_JIT_CACHE": "off", "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "run", str(PAPER), "--config", str(toml),
                        "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=120, env=env,
                       cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("avp-sumo: error: ") and "jit_flags" in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not target.exists()
    assert not (out / "summary.json").exists()


def test_jit_without_cache_compiles_without_a_shell(tmp_path: Path) -> None:
    """With the cache off the problem is still compiled (by our argument-list call, not CasADi's
    shell plugin) and gives the same numbers as the interpreted function."""
    probe = r"""
import json, numpy as np, casadi as ca
from avp_sumo.control import mpc
x = ca.SX.sym("x", 3)
f = ca.Function("probe", [x], [ca.sin(x) * x[0] + x[2] ** 2])
fj, compiled, lib = mpc._jit(f, "-O2")
v = np.array([0.3, -1.2, 2.0])
print(json.dumps({"compiled": compiled, "lib": lib, "cc": mpc._c_compiler(),
                  "err": float(np.abs(np.array(fj(v)) - np.array(f(v))).max())}))
"""
    env = {**os.environ, "AVP_SUMO_JIT_CACHE": "off", "TMPDIR": str(tmp_path)}
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, env=env,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    import json

    res = json.loads(r.stdout.strip().splitlines()[-1])
    if res["cc"] is None:
        assert res["compiled"] is False
        return
    assert res["compiled"] is True and res["lib"] is None and res["err"] < 1e-12
    # nothing left behind in the working directory (temporaries live in a private directory)
    assert list(tmp_path.glob("*.c")) == [] and list(tmp_path.glob("*.so")) == []


def _calls(tree: ast.AST) -> list[tuple[str, ast.Call]]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            fn = node.func
            name = fn.attr if isinstance(fn, ast.Attribute) else fn.id if isinstance(fn, ast.Name) else ""
            base = fn.value.id if isinstance(fn, ast.Attribute) and isinstance(fn.value, ast.Name) else ""
            out.append((f"{base}.{name}" if base else name, node))
    return out


def test_no_module_runs_a_shell() -> None:
    """Audit of the package source: no shell=True, os.system/popen/exec*, commands, and no CasADi
    'shell' compiler; every subprocess call takes an argument list."""
    offenders = []
    for py in sorted((ROOT / "avp_sumo").rglob("*.py")):
        src = py.read_text(encoding="utf-8")
        tree = ast.parse(src)
        rel = py.relative_to(ROOT)
        for name, call in _calls(tree):
            if name in ("os.system", "os.popen", "os.execl", "os.execlp", "os.execv", "os.execvp", "os.spawnl",
                        "os.spawnlp", "pty.spawn", "subprocess.getoutput", "subprocess.getstatusoutput"):
                offenders.append(f"{rel}:{call.lineno}: {name}")
            for kw in call.keywords:
                if kw.arg == "shell" and not (isinstance(kw.value, ast.Constant) and kw.value.value is False):
                    offenders.append(f"{rel}:{call.lineno}: shell={ast.unparse(kw.value)}")
            if name.startswith("subprocess.") and call.args and isinstance(call.args[0], (ast.Constant, ast.JoinedStr,
                                                                                         ast.BinOp)):
                offenders.append(f"{rel}:{call.lineno}: {name} with a command string")
        for node in ast.walk(tree):
            if isinstance(node, ast.Dict):
                for k, v in zip(node.keys, node.values, strict=True):
                    if isinstance(k, ast.Constant) and k.value == "compiler" and isinstance(v, ast.Constant) \
                            and v.value == "shell":
                        offenders.append(f"{rel}:{node.lineno}: CasADi 'shell' compiler")
    assert offenders == []
