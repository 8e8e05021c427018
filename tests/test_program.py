"""The test program (ftplan/program/, evaluation/spec.py, sortie/prior.py): the spec checked
against an independent computation from the belief's grid sigma, bad input as one line, and a
two-sortie program on the stand-in whose second belief holds the first sortie's samples."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ftplan.core.errors import ConfigError
from ftplan.evaluation.spec import CmLevel, DerivativeBands, Spec, evaluate_spec, load_spec
from ftplan.sortie.folder import Sortie

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "sorties" / "example"


def _percentile(values: list[float], q: float) -> float:
    """Linear interpolation between order statistics, by hand (numpy's default method)."""
    v = sorted(values)
    rank = q / 100.0 * (len(v) - 1)
    lo = math.floor(rank)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (rank - lo) * (v[hi] - v[lo])


@pytest.fixture(scope="module")
def example():
    sortie = Sortie.load(EXAMPLE)
    return sortie, sortie.model.load()


@pytest.mark.parametrize("stat", ["max", "p90", "p50"])
def test_spec_metric_matches_an_independent_computation(example, stat: str) -> None:
    sortie, state = example
    # half the grid unreachable: the metric must ignore those points
    weights = np.where(np.arange(state.grid.shape[0]) % 2 == 0, 1.0, 0.0)
    weights /= weights.sum()
    _, var = state.belief.predict(state.grid)
    two_sigma = [2.0 * math.sqrt(v) for v, w in zip(var, weights, strict=True) if w > 0]
    want = max(two_sigma) if stat == "max" else _percentile(two_sigma, float(stat[1:]))
    spec = Spec(CmLevel(level=want * 1.001, statistic=stat))
    got = evaluate_spec(spec, state.belief, state.grid, weights, state.models, sortie.settings)
    assert got.cm_2sigma == pytest.approx(want, rel=1e-9)
    assert got.met  # no derivative bands: the Cm level alone
    tight = Spec(CmLevel(level=want * 0.999, statistic=stat))
    assert not evaluate_spec(
        tight, state.belief, state.grid, weights, state.models, sortie.settings
    ).met
    # per Mach: the statistic over that Mach's reachable points only
    for m in got.machs:
        at = [
            2.0 * math.sqrt(v)
            for v, w, x in zip(var, weights, state.grid, strict=True)
            if w > 0 and abs(x[0] - m.mach) < 1e-6
        ]
        assert m.n_points == len(at)
        ref = max(at) if stat == "max" else _percentile(at, float(stat[1:]))
        assert m.cm_2sigma == pytest.approx(ref, rel=1e-9)


def test_derivative_bands_decide_the_spec(example) -> None:
    from ftplan.evaluation.stability import derivative_table

    sortie, state = example
    table = derivative_table(state.belief, state.models, sortie.settings)
    widest = max(2.0 * r["cm_alpha_sd"] for r in table["rows"])
    loose = Spec(CmLevel(level=10.0), DerivativeBands(cm_alpha=widest * 1.001))
    tight = Spec(CmLevel(level=10.0), DerivativeBands(cm_alpha=widest * 0.999))
    args = (state.belief, state.grid, state.weights, state.models, sortie.settings)
    assert evaluate_spec(loose, *args).met
    res = evaluate_spec(tight, *args)
    assert not res.met and not res.derivatives_met
    # exactly the widest Mach point fails
    failing = [m.mach for m in res.machs if not m.met]
    worst = max(table["rows"], key=lambda r: r["cm_alpha_sd"])["mach"]
    assert failing == [worst]


def test_default_spec_loads() -> None:
    spec = load_spec()
    assert spec.cm_2sigma.level > 0


@pytest.mark.parametrize(
    "text",
    [
        "cm_2sigma: {level: 0.02, statistic: p200}\n",
        "cm_2sigma: {level: -1}\n",
        "cm_2sigma: {level: 0.02}\nderivatives: {cm_beta: 1}\n",
        "- not a mapping\n",
    ],
)
def test_bad_spec_is_one_config_error(tmp_path: Path, text: str) -> None:
    f = tmp_path / "spec.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_spec(f)
    assert "\n" not in str(e.value) and str(f) in str(e.value)


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ftplan.cli", *args],
        cwd=cwd, capture_output=True, text=True, timeout=120,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip


def test_cli_bad_input_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("cm_2sigma: {level: 0.02, statistic: sometimes}\n")
    cases = [
        ("program", "status", str(tmp_path / "missing")),
        ("program", "next", str(tmp_path / "missing")),
        ("program", "new", str(tmp_path / "p"), "--spec", str(bad)),
        ("program", "new", str(tmp_path / "q"), "--spec", str(tmp_path / "nope.yaml")),
        ("program", "new", str(tmp_path / "r"), "--policy", "random"),
    ]
    for args in cases:
        r = _cli(*args, cwd=tmp_path)
        assert r.returncode != 0, args
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("ftplan: error:"), (args, r.stderr)
        assert "Traceback" not in r.stderr
    assert not (tmp_path / "p").exists()  # a bad spec writes nothing


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_two_sorties_carry_the_belief(tmp_path: Path) -> None:
    from ftplan.program.fly import fly_next
    from ftplan.program.folder import Program
    from ftplan.program.progress import program_status
    from ftplan.sortie.store import load_belief

    never = tmp_path / "never.yaml"
    never.write_text("cm_2sigma: {level: 1.0e-9}\n")
    prog = Program.create(tmp_path / "prog", policy="greedy", cards=1, spec_file=never)
    first = fly_next(prog)
    b1 = load_belief(first.model.belief_file())
    second = prog.next_sortie()
    assert second.info.prior == ("../01",) and second.n_baseline == 0
    assert second.phase.value == "fit-baseline"
    second = fly_next(prog)  # resumes the sortie `next` created
    assert [s.kind for s in second.slots()] == ["planned"]
    b2 = load_belief(second.model.belief_file())
    # every sample of sortie 1's belief is in sortie 2's, first and in order
    assert b2.n > b1.n
    np.testing.assert_array_equal(b2.x[: b1.n], b1.x)
    np.testing.assert_array_equal(b2.y[: b1.n], b1.y)
    st = program_status(prog)
    assert [r["sortie"] for r in st["sorties"]] == ["01", "02"]
    assert st["sorties"][1]["cum_fuel_lb"] > st["sorties"][0]["cum_fuel_lb"] > 0
    assert st["burn_down"] and not st["spec_met"]
    assert sum(t["flown"] for t in st["test_points"]) == 3 + 1 + 1


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_program_killed_mid_card_resumes_where_it_stopped(tmp_path: Path) -> None:
    """`ftplan program fly` killed (SIGKILL, no clean-up) while the stand-in flies a card: run
    again, it flies that card again and finishes the sortie; what was recorded before the kill
    is kept byte for byte."""
    import os
    import signal
    import time

    from ftplan.program.folder import Program

    prog = Program.create(tmp_path / "prog", policy="greedy", cards=1, max_sorties=1)
    sortie_dir = prog.sortie_path(1)
    cmd = [sys.executable, "-m", "ftplan.cli", "program", "fly", str(prog.path)]
    first = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    card2 = sortie_dir / "maneuvers" / "02_baseline" / "telemetry.csv"
    deadline = time.monotonic() + 300
    while not (card2.exists() and card2.stat().st_size > 0):  # card 2 is being recorded
        assert first.poll() is None, first.stderr.read().decode() if first.stderr else ""
        assert time.monotonic() < deadline, "card 2 never started"
        time.sleep(0.05)
    os.kill(first.pid, signal.SIGKILL)
    first.wait()
    card1 = sortie_dir / "maneuvers" / "01_baseline" / "telemetry.csv"
    kept = card1.read_bytes()
    assert not (sortie_dir / "maneuvers" / "02_baseline" / "recording.yaml").exists() or (
        "complete" not in (sortie_dir / "maneuvers" / "02_baseline" / "recording.yaml").read_text()
    ), "killed too late to test a resume mid-card"

    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=500)
    assert again.returncode == 0, again.stderr
    assert "Traceback" not in again.stderr
    sortie = Sortie.load(sortie_dir)
    assert sortie.phase.value == "done"
    assert card1.read_bytes() == kept
    assert [s.kind for s in sortie.slots()] == ["baseline"] * 3 + ["planned"]
    assert all(s.updated for s in sortie.slots())
    events = [e["event"] for e in sortie.events()]
    # card 2's cut recording discarded (kept aside, not deleted), then flown again
    i = events.index("recording_discarded")
    assert events[i - 1] == "recording_started" and events[i + 1] == "recording_started"
    assert events.count("recording_discarded") == 1 and events.count("updated") == 4
