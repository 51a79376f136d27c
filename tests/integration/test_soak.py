"""The 20-run soak (``benchmarks/soak.py --ci``): runs, records, resumes, and its table.

Small generated lot, one AVP, 60 s horizon, five faults (none, dropout 0.99, noise 0.5 m / 10° /
1 m/s, blind sensors, noise 2 m / 30° / 3 m/s), two densities, two seeds; each run in its own
process, two workers. Asserts what the harness promises: one valid record per point, the table
with every fault, a resume that reruns only the missing or damaged records, and the invariant
with faults off (0 collisions, 0 constraint violations).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOAK = ROOT / "benchmarks" / "soak.py"


def _soak(out: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(SOAK), "--ci", "--out", str(out), "--workers", "2"],
                          capture_output=True, text=True, timeout=1200, env=env)


def _row(table: str, name: str) -> dict[str, int]:
    lines = table.splitlines()
    head = [c.strip() for c in lines[0].split("|")]
    for ln in lines[2:]:
        cells = [c.strip() for c in ln.split("|")]
        if cells[0] == name:
            return {h: int(c) for h, c in zip(head[1:], cells[1:], strict=True)}
    raise AssertionError(f"no row {name!r} in\n{table}")


def test_soak_ci_runs_records_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "soak"
    r = _soak(out)
    assert r.returncode == 0, r.stderr[-3000:]
    recs = sorted((out / "runs").glob("*.json"))
    assert len(recs) == 20
    for f in recs:
        rec = json.loads(f.read_text())
        assert rec["status"] == "ok", rec.get("error")
        assert rec["key"] == f.stem and len(rec["avps"]) == 1
    table = (out / "table.txt").read_text()
    assert table.strip() in r.stdout
    total = _row(table, "TOTAL")
    assert total["runs"] == 20 and total["AVPs"] == 20 and total["run errors"] == 0
    for fault in ("none", "dropout_0.99", "noise_0.5", "blind", "noise_2"):
        assert _row(table, fault)["runs"] == 4
    clean = _row(table, "none")
    assert clean["collisions"] == 0 and clean["violations"] == 0 and clean["SUMO collisions"] == 0

    # resume: a corrupt record and one without its AVP entries are redone, nothing else
    recs[0].write_text("{", encoding="utf-8")
    bad = json.loads(recs[1].read_text())
    bad["avps"] = []
    recs[1].write_text(json.dumps(bad), encoding="utf-8")
    r2 = _soak(out)
    assert r2.returncode == 0, r2.stderr[-3000:]
    assert "18 done before, 2 to run" in r2.stderr, r2.stderr
    for f in recs[:2]:
        rec = json.loads(f.read_text())
        assert rec["status"] == "ok" and len(rec["avps"]) == 1
    assert _row((out / "table.txt").read_text(), "TOTAL")["runs"] == 20
