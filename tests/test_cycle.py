"""The sortie cycle on the stand-in: baseline, fit, plan, update; phases; re-analysis from disk.

Recordings here go straight from the stand-in into ManeuverRecording (no UDP, for speed); the
UDP path is tested end to end in test_campaign.py.
"""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest

from ftplan import cycle as wf
from ftplan.core.errors import SortieError
from ftplan.core.fileio import read_mapping, read_npz
from ftplan.sortie.folder import Phase, Sortie
from ftplan.sources import make_standin

pytestmark = pytest.mark.slow


def _record(sortie: Sortie, standin) -> wf.RecordingSummary:
    card = wf.next_card(sortie)
    standin.transition(card.maneuver)
    rec = wf.begin_recording(sortie, source="sim")
    standin.fly(card.maneuver, send=rec.write)
    return rec.close("complete")


@pytest.fixture(scope="module")
def fitted(tmp_path_factory, settings):
    """A greedy sortie with its three baseline maneuvers flown and fitted (2 planner cards)."""
    path = tmp_path_factory.mktemp("wf") / "fitted"
    sortie = Sortie.create(
        path, "greedy", dataclasses.replace(settings, planner_maneuvers=2), seed=3, source="sim"
    )
    standin = make_standin(sortie, seed=3)
    debriefs = []
    for _ in range(3):
        _record(sortie, standin)
        debriefs.append(wf.update(sortie))
    fit = wf.fit_baseline(sortie)
    return path, fit, debriefs


def _copy(fitted, tmp_path) -> Sortie:
    dest = tmp_path / "copy"
    shutil.copytree(fitted[0], dest)
    return Sortie.load(dest)


def test_baseline_debriefs_and_fit(fitted):
    path, fit, debriefs = fitted
    assert [d.index for d in debriefs] == [1, 2, 3]
    for d, mach in zip(debriefs, (0.5, 0.7, 0.9), strict=True):
        assert d.kind == "baseline" and d.maneuver.mach == mach
        # vs the card, so it includes the seeded pilot execution errors (peak, rate, delay)
        assert d.nz_rms_error_g < 0.3 and d.mach_max_dev < 0.08
        assert d.samples > 50 and d.gaps == 0
        assert d.U is None and d.dU is None  # no GP before fit-baseline
    assert debriefs[0].fuel_since_previous_lb is None
    assert debriefs[1].fuel_since_previous_lb > debriefs[1].fuel_burned_lb > 0  # + transition
    assert fit.U0 > 0 and fit.n_train > 150
    assert fit.true_rmse is not None  # flown on the stand-in: truth exists
    sortie = Sortie.load(path)
    assert sortie.phase is Phase.PLAN
    assert set(read_npz(sortie.model.dir / "grid.npz")) >= {"grid", "weights", "true_cm"}
    assert read_npz(sortie.model.dir / "grid.npz")["grid"].shape == (390, 8)


def test_wrong_phase_changes_nothing(fitted, tmp_path):
    sortie = _copy(fitted, tmp_path)
    before = sorted(p.name for p in sortie.path.rglob("*"))
    with pytest.raises(SortieError, match="phase is 'plan'.*ftplan plan"):
        wf.update(sortie)
    with pytest.raises(SortieError, match="phase is 'plan'"):
        wf.fit_baseline(sortie)
    with pytest.raises(SortieError, match="phase is 'plan'"):
        wf.begin_recording(sortie)
    assert sorted(p.name for p in sortie.path.rglob("*")) == before


def test_plan_fly_update_metrics_and_acquisition_from_disk(fitted, tmp_path):
    sortie = _copy(fitted, tmp_path)
    seen = []
    card = wf.plan(sortie, progress=lambda d, t: seen.append((d, t)))
    assert seen and card.kind == "planned" and card.index == 4 and card.k == 1
    assert card.expected_fuel_lb > 0 and card.rationale
    assert sortie.phase is Phase.FLY
    _record(sortie, make_standin(sortie))
    d = wf.update(sortie)
    # dU_1 = (U_0 - U_1) / U_0 (facts.md section 1) with both U recomputed in plain numpy from
    # the files: the belief the plan saw (after baseline) and the updated model/gp.npz
    grid = read_npz(sortie.model.dir / "grid.npz")
    u0 = _u_from_files(sortie.model.plan_dir(4) / "gp.npz", grid)
    u1 = _u_from_files(sortie.model.dir / "gp.npz", grid)
    assert pytest.approx(u0, rel=1e-6) == d.U0 and pytest.approx(u1, rel=1e-6) == d.U
    assert d.dU == pytest.approx((u0 - u1) / u0, rel=1e-5)
    assert 0 < d.dU < 1 and d.cum_dU == pytest.approx(d.dU)
    assert d.fuel_since_previous_lb > d.fuel_burned_lb > 0
    assert d.true_rmse is not None and d.n_train > fitted[1].n_train
    _check_acquisition_from_folder(sortie, index=4)
    # an update killed after saving gp.npz but before its debrief: running it again must not
    # condition on the same maneuver twice
    sortie.slots()[-1].debrief_path.unlink()
    again = wf.update(sortie)
    assert again.n_train == d.n_train and again.dU == pytest.approx(d.dU)


def _matern52(a, b, ls, s2):
    d = (a[:, None, :] - b[None, :, :]) / ls
    r = np.sqrt((d * d).sum(-1))
    return s2 * (1 + np.sqrt(5) * r + 5 / 3 * r * r) * np.exp(-np.sqrt(5) * r)


def _posterior_variance(gp):
    """(z, post_var): input scaling and the latent posterior variance at given points, in plain
    numpy from a gp.npz's arrays (R&W eq. 2.26)."""
    lo, hi = gp["scale_lower"], gp["scale_upper"]
    span = np.where(hi - lo > 0, hi - lo, 1.0)

    def z(x):
        return (x - lo) / span

    ls, s2, sn2 = gp["length_scales"], float(gp["signal_variance"]), float(gp["noise_variance"])

    def post_var(xtrain, xe):
        k = _matern52(xtrain, xtrain, ls, s2) + sn2 * np.eye(len(xtrain))
        ke = _matern52(xtrain, xe, ls, s2)
        return s2 - np.einsum("ij,ij->j", ke, np.linalg.solve(k, ke))

    return z, post_var


def _u_from_files(gp_path, grid) -> float:
    gp = read_npz(gp_path)
    z, post_var = _posterior_variance(gp)
    return float(grid["weights"] @ post_var(z(gp["x"]), z(grid["grid"])))


def _check_acquisition_from_folder(sortie: Sortie, index: int) -> None:
    """Recompute three candidates' J_acq with plain numpy (R&W eq. 2.26) from the files alone."""
    pdir = sortie.model.plan_dir(index)
    gp = read_npz(pdir / "gp.npz")
    grid = read_npz(sortie.model.dir / "grid.npz")
    rationale = read_mapping_json(pdir / "rationale.json")
    cands = sortie.model.candidates(index)
    z, pv = _posterior_variance(gp)
    xe = z(grid["grid"])

    def post_var(xtrain):
        return pv(xtrain, xe)

    x = z(gp["x"])
    var0 = post_var(x)
    rows = rationale["candidates"]
    jacq = np.array([r["j_acq"] for r in rows])
    for i in (int(np.argmax(jacq)), int(np.argmin(jacq)), len(rows) // 2):
        m, traj = cands[i]
        assert rows[i]["id"] == m.id
        j = grid["weights"] @ (var0 - post_var(np.vstack([x, z(traj)])))
        assert j == pytest.approx(rows[i]["j_acq"], rel=1e-5, abs=1e-12)


def read_mapping_json(path):
    import json

    return json.loads(path.read_text())


def test_force_moves_a_recording_aside(fitted, tmp_path):
    sortie = _copy(fitted, tmp_path)
    wf.plan(sortie)
    standin = make_standin(sortie)
    _record(sortie, standin)
    assert sortie.phase is Phase.UPDATE
    with pytest.raises(SortieError, match="already recorded.*--force"):
        wf.begin_recording(sortie)
    slot = sortie.slots()[-1]
    first = slot.telemetry_path.read_text()
    rec = wf.begin_recording(sortie, force=True, source="sim")
    rec.discard()
    kept = list((slot.path / "discarded").glob("telemetry-*.csv"))
    assert first in [p.read_text() for p in kept]  # moved aside, never destroyed
    assert sortie.phase is Phase.FLY
    assert [e["event"] for e in sortie.events()].count("recording_discarded") == 2


def test_corrupt_model_file_is_one_line(fitted, tmp_path):
    sortie = _copy(fitted, tmp_path)
    (sortie.model.dir / "grid.npz").write_bytes(b"not a zip")
    with pytest.raises(SortieError, match="grid.npz") as e:
        wf.plan(sortie)
    assert "\n" not in str(e.value)
    (sortie.model.dir / "grid.npz").unlink()
    shutil.copy(fitted[0] / "model" / "grid.npz", sortie.model.dir / "grid.npz")
    (sortie.model.dir / "fit.yaml").write_text("U0: -1\n")
    with pytest.raises(SortieError, match="fit.yaml: U0"):
        wf.plan(sortie)


def test_hand_edited_gp_arrays_name_the_file(fitted, tmp_path):
    # x and y out of step, or NaN in x: the message must say which file, not just "GP needs"
    sortie = _copy(fitted, tmp_path)
    gp = sortie.model.dir / "gp.npz"
    good = read_npz(gp)
    for bad in ({"y": good["y"][:-5]}, {"x": np.where(np.eye(*good["x"].shape), np.nan, 0.0)}):
        np.savez(gp, **{**good, **bad})
        with pytest.raises(SortieError, match=r"model/gp.npz: corrupt GP belief") as e:
            sortie.model.load()
        assert "\n" not in str(e.value)


def test_status_lines(fitted):
    st = wf.status(Sortie.load(fitted[0]))
    assert st.phase == "plan" and st.baseline_done == 3 and st.planned_total == 2
    assert len(st.cards) == 3 and all("[updated]" in c for c in st.cards)


def test_status_flags_a_recording_cut_short(tmp_path, settings):
    # kill -9 mid-recording: telemetry.csv exists but the recorder never wrote recording.yaml
    sortie = Sortie.create(tmp_path / "s", "mcts", settings, source="sim")
    wf.next_card(sortie)
    slot = sortie.slots()[-1]
    slot.telemetry_path.write_text("time_s [s],maneuver_id\n0.0,x\n")
    (line,) = wf.status(sortie).cards
    assert "cut short" in line and "fly --force" in line
    slot.recording_path.write_text("frames: 1\n")
    assert "[recorded]" in wf.status(sortie).cards[0]


def test_missing_telemetry_column_is_one_line(tmp_path, settings):
    # a hand-edited CSV without nz_g (or fuel_lb) was a KeyError traceback in the debrief
    from ftplan.telemetry.channels import CHANNELS

    sortie = Sortie.create(tmp_path / "s", "mcts", settings, source="sim")
    wf.next_card(sortie)
    slot = sortie.slots()[-1]
    cols = [f"{c.name} [{c.unit}]" for c in CHANNELS if c.name != "nz_g"] + ["maneuver_id"]
    row = ",".join(["0.5"] * (len(cols) - 1) + ["m"])
    slot.telemetry_path.write_text(",".join(cols) + "\n" + (row + "\n") * 3)
    with pytest.raises(SortieError, match=r"telemetry.csv: missing column\(s\) nz_g") as e:
        wf.update(sortie)
    assert "\n" not in str(e.value) and not slot.debrief_path.exists()
    assert f"`ftplan fly {sortie.path} --force` redoes it" in str(e.value)  # the way on
    slot.telemetry_path.write_text("")  # killed between open and header
    with pytest.raises(SortieError, match=r"empty file .*fly .* --force` redoes it"):
        wf.update(sortie)


def test_acquisition_recomputed_from_the_example_sortie():
    from pathlib import Path

    example = Sortie.load(Path(__file__).resolve().parent.parent / "sorties" / "example")
    _check_acquisition_from_folder(example, index=10)


def test_xplane_sortie_has_no_truth_and_still_reports(tmp_path, settings):
    """A sortie recorded from X-Plane: no truth on the grid, true RMSE None, report works."""
    import math

    from ftplan.report import build_report

    sortie = Sortie.create(
        tmp_path / "xp", "fixed", dataclasses.replace(settings, planner_maneuvers=1), seed=2
    )
    standin = make_standin(sortie, seed=2)

    def fly(source: str) -> None:
        card = wf.next_card(sortie)
        standin.transition(card.maneuver)
        rec = wf.begin_recording(sortie, source=source)
        standin.fly(card.maneuver, send=lambda f: rec.write({**f, "cm_true": math.nan}))
        rec.close("complete")
        wf.update(sortie)

    for _ in range(3):
        fly("xplane")
    fit = wf.fit_baseline(sortie)
    assert fit.true_rmse is None
    assert "true_cm" not in read_npz(sortie.model.dir / "grid.npz")
    wf.plan(sortie)
    fly("xplane")
    (m,) = build_report([sortie.path]).metrics
    assert m.k == 1 and m.true_rmse == (None, None) and not m.has_truth
    assert m.du_tot > 0 and m.fuel_lb > 0


def _budgeted(fitted, tmp_path, budget_lb: float, **fuel_budget) -> Sortie:
    """A copy of the fitted sortie turned into a fuel-budgeted one (its config snapshot)."""
    from ftplan.core.fileio import atomic_write_yaml
    from ftplan.settings import with_fuel_budget

    sortie = _copy(fitted, tmp_path)
    s = with_fuel_budget(sortie.settings, budget_lb)
    s = dataclasses.replace(s, fuel_budget=dataclasses.replace(s.fuel_budget, **fuel_budget))
    atomic_write_yaml(sortie.path / "config.yaml", s.to_dict())
    return Sortie.load(sortie.path)


def test_fuel_budget_too_small_for_any_card_ends_the_sortie(fitted, tmp_path):
    sortie = _budgeted(fitted, tmp_path, 4.0, reserve_lb=3.0)
    assert sortie.phase is Phase.PLAN and sortie.fuel_budgeted
    assert wf.plan(sortie) is None
    end = read_mapping(sortie.end_path)
    assert end["reason"] == "fuel budget" and end["budget_lb"] == 4.0
    assert end["burned_lb"] == 0.0 and end["left_lb"] == pytest.approx(1.0)
    assert end["next_card_needs_lb"] > 1.0
    assert sortie.phase is Phase.DONE and sortie.model.rationale(4) is None
    assert sortie.next_command().startswith("ftplan report")
    # the CLI says so in one line and points at the report
    from typer.testing import CliRunner

    from ftplan.cli import app

    again = _budgeted(fitted, tmp_path / "cli", 4.0, reserve_lb=3.0)
    r = CliRunner().invoke(app, ["plan", str(again.path)], catch_exceptions=False)
    assert r.exit_code == 0 and "fuel budget spent: 0 of 4 lb burned (reserve 3 lb)" in r.stdout
    assert "next: ftplan report" in r.stdout


def test_fuel_budgeted_sortie_plans_what_fits_and_counts_burned_fuel(fitted, tmp_path):
    sortie = _budgeted(fitted, tmp_path, 5000.0, max_maneuvers=2)
    standin = make_standin(sortie)
    lefts = []
    while sortie.phase is not Phase.DONE:
        card = wf.plan(sortie)
        r = sortie.model.rationale(card.index)
        lefts.append(r["fuel_budget"]["left_lb"])
        assert card.expected_fuel_lb <= r["fuel_budget"]["left_lb"]
        _record(sortie, standin)
        wf.update(sortie)
    # the cap (max_maneuvers) stopped it, not the budget; the second card saw the first's burn
    assert len(lefts) == 2 and not sortie.end_path.exists()
    burned = sortie.read_debrief(sortie.slots()[-2]).fuel_since_previous_lb
    assert lefts[0] - lefts[1] == pytest.approx(burned, rel=1e-6)


def test_repeat_rationale_compares_with_the_best_new_card():
    from ftplan.cycle.plan import repeat_note
    from ftplan.planners import CandidateScore, PlanningState, Rationale

    def row(i, j, q, reward):
        return CandidateScore(i, j, None, q, reward, 1.0, 0.0, 0.0, 10.0)

    rationale = Rationale(
        policy="lookahead",
        seed=0,
        simulations=0,
        jacq_median=0.02,
        uncertainty=0.1,
        state=PlanningState(0.7, 3000.0),
        best="A",
        runner_up="B",
        candidates=(row("A", 0.02, 3.0, 1.0), row("B", 0.01, 2.5, 0.9), row("C", 0.03, 2.0, 1.2)),
        ranking=("A", "B", "C"),
    )
    assert repeat_note(rationale, ["B"], 0.1) is None  # A is new
    note = repeat_note(rationale, ["A", "C", "A"], 0.1)
    assert (note.times_flown_before, note.value, note.best_new, note.best_new_value) == (
        2,
        3.0,
        "B",
        2.5,
    )
    assert note.expected_dU == pytest.approx(0.2) and note.best_new_expected_dU == pytest.approx(
        0.1
    )
    from ftplan.presentation import why_line

    why = dataclasses.replace(rationale, repeat=note)
    assert "repeat (flown 2x before): expected ΔU 0.2, value 3 vs best new card B" in why_line(why)
    assert Rationale.from_dict(json.loads(json.dumps(why.to_dict()))) == why  # round trip
    # a spec-directed plan (u0 None): its J_acq is over the spec's targets, so no ΔU of U is
    # claimed; the policy's values stay
    spec = repeat_note(rationale, ["A", "C", "A"], None)
    assert spec.expected_dU is None and spec.best_new_expected_dU is None
    assert (spec.value, spec.best_new, spec.best_new_value) == (3.0, "B", 2.5)
