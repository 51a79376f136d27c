"""Golden runs (tests/golden/golden.py): the summaries, events and telemetry recorded before the
agent-core redesign, reproduced exactly (wall-clock figures aside)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.golden.golden import CASES, Case, golden_path, run_case


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_golden_run_is_unchanged(case: Case, tmp_path: Path) -> None:
    want = json.loads(golden_path(case).read_text(encoding="utf-8"))
    got = json.loads(json.dumps(run_case(case, tmp_path)))  # the same JSON round trip as the record
    assert got["summary"] == want["summary"]
    for i, (g, w) in enumerate(zip(got["events"], want["events"], strict=False)):
        assert g == w, f"event {i} differs"
    assert len(got["events"]) == len(want["events"])
    assert got["telemetry"] == want["telemetry"]
