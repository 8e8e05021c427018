"""The example sortie re-derived from its recorded telemetry with today's code is byte-identical
to the shipped one (tests/rederive.py: the cycle the CLI runs, on the sortie's own config
snapshot, one BLAS thread as the campaign flies); only clock readings differ."""

from __future__ import annotations

from pathlib import Path

import pytest
from rederive import compare, rederive

EXAMPLE = Path(__file__).resolve().parent.parent / "sorties" / "example"


@pytest.mark.slow
def test_example_sortie_rederives_byte_identical(tmp_path):
    derived = rederive(EXAMPLE, tmp_path / "example")
    same, diffs = compare(EXAMPLE, derived)
    assert "model/gp.npz" in same and "plans/04/candidates.npz" in same
    assert "maneuvers/10_planned/debrief.yaml" in same and "plans/10/rationale.json" not in same
    bad = [d.line() for d in diffs if not d.only_timing() and d.path != "events.jsonl"]
    how = "regenerate with `python tests/rederive.py --write` where a format changed"
    assert not bad, f"re-derived example differs ({how}):\n" + "\n".join(bad)
    # events.jsonl is the flight's history: the same cycle events, numbers to 1e-12 relative
    (log,) = [d for d in diffs if d.path == "events.jsonl"] or [None]
    if log is not None:
        assert not (log.added or log.removed) and log.rel < 1e-12, log.line()
