"""The example sortie re-derived from its recorded telemetry with today's code is byte-identical
to the shipped one (tests/rederive.py: the cycle the CLI runs, on the sortie's own config
snapshot, one BLAS thread as the campaign flies); only clock readings differ."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ftplan.campaign.run import SINGLE_THREAD_ENV

HERE = Path(__file__).resolve().parent
EXAMPLE = HERE.parent / "sorties" / "example"


@pytest.mark.slow
def test_example_sortie_rederives_byte_identical():
    # In a fresh process pinned to one BLAS thread, as campaign workers run. In the suite's own
    # process the in-process limit did not hold (the test passed alone, failed after the
    # others: OpenBLAS's thread count is process-wide, and two threads sum in another order,
    # ~1e-13 in U and dU); which earlier test leaves it changed is not pinned down.
    env = {**os.environ, **SINGLE_THREAD_ENV}
    run = subprocess.run(
        [sys.executable, str(HERE / "rederive.py"), str(EXAMPLE), "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    out = json.loads(run.stdout)
    same, diffs = out["same"], out["diffs"]
    assert "plans/04/candidates.npz" in same and "plans/10/rationale.json" not in same
    # Byte-identical on the machine that derived it; elsewhere another OpenBLAS build sums in
    # another order (round 6: ~1e-13 in U and dU on a new machine, the old code alike), so a
    # derived file may differ in its numbers by no more than that, never in keys or text.
    bad = [
        d["line"]
        for d in diffs
        if not d["only_timing"]
        and d["path"] != "events.jsonl"
        and (d["added"] or d["removed"] or d["missing"] or d["extra"] or not d["rel"] < 1e-10)
    ]
    how = "regenerate with `python tests/rederive.py --write` where a format changed"
    assert not bad, f"re-derived example differs ({how}):\n" + "\n".join(bad)
    # events.jsonl is the flight's history (not re-written): the same cycle events, numbers
    # within the same BLAS-order tolerance
    for log in (d for d in diffs if d["path"] == "events.jsonl"):
        assert not (log["added"] or log["removed"]) and log["rel"] < 1e-10, log["line"]
