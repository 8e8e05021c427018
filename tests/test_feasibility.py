"""Feasibility pruning (issue 8): the planner's verdicts against the stand-in's own check, the
control law against JSBSim's FCS, and pruned candidates in every planner and the cycle."""

from __future__ import annotations

import dataclasses
import itertools
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from ftplan.aero import AeroModels
from ftplan.aero.authority import stick_needed
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.synthesis import synthesize
from ftplan.planners import PlanningState, Rationale, make_planner
from ftplan.planners.base import SearchProblem, SearchSettings
from ftplan.planners.feasibility import assess
from ftplan.presentation import why_line
from ftplan.settings import load_settings
from ftplan.telemetry.recorder import read_telemetry

ROOT = Path(__file__).resolve().parents[1]
BASELINES = (ROOT / "tests" / "samples" / "planned", ROOT / "sorties" / "example")


def _table_ii(settings) -> list[Maneuver]:
    """All 144 combinations of Table II, the paper's hand-pruned M0.5 / 4 g included."""
    sp = settings.action_space
    return [
        Maneuver(mach=m, gdot_up=u, gdot_down=d, g_peak=p, g_min=n)
        for m, p, n, u, d in itertools.product(
            sp.mach, sp.g_peak, sp.g_min, sp.gdot_up, sp.gdot_down
        )
    ]


@pytest.fixture(scope="module", params=BASELINES, ids=lambda p: p.name)
def baseline_models(request, ftplan_settings) -> AeroModels:
    """The ftplan cost models fitted on a real baseline (three cards flown on the stand-in)."""
    tels = [
        read_telemetry(p / "telemetry.csv")
        for p in sorted((request.param / "maneuvers").glob("0[123]_baseline"))
    ]
    assert len(tels) == 3
    return AeroModels.fit_from_baseline([t.columns for t in tels], ftplan_settings)


# --------------------------------------------------------------------------- oracles


@pytest.mark.parametrize("fuel_lb", [6972.0, 5000.0, 4650.0, 4000.0, 3000.0, 2000.0])
def test_verdicts_match_the_standins_own_trim_check(ftplan_settings, baseline_models, fuel_lb):
    """Planner verdicts (fitted models + documented control law, the ftplan profile's
    tolerance) against StandIn.feasible (JSBSim's steady pull-up trim within stick authority)
    over all 144 cards of Table II, at the fuel states of a sortie (5,000 lb at the start).

    Full internal fuel (6,972 lb, more than a sortie starts with): the stand-in cannot trim
    M0.5 / 3 g and flies it to 2.85-2.91 g; within the 0.1 g tolerance the model may keep it
    (a miss), nothing else. At 2,000 lb M0.6 / 2 g trims on the leading-edge flap's switch,
    which the stand-in's check bridges (f16.holds_pullup)."""
    from ftplan.sim import StandIn

    s = ftplan_settings
    standin = StandIn(s, fuel_lb=fuel_lb)
    w = s.aircraft.zero_fuel_weight_lb + fuel_lb
    confusion = {"pruned, infeasible": 0, "false prune": 0, "missed": 0, "kept, feasible": 0}
    wrong = []
    for m in _table_ii(s):
        oracle = standin.feasible(m)[0]
        ours = assess(synthesize(m, baseline_models, s, w), baseline_models, s, w).ok
        key = {
            (False, False): "pruned, infeasible",
            (False, True): "false prune",
            (True, False): "missed",
            (True, True): "kept, feasible",
        }[(ours, oracle)]
        confusion[key] += 1
        if ours != oracle:
            wrong.append(m.id)
    print(f"fuel {fuel_lb:.0f} lb: {confusion}")
    if fuel_lb > s.flight.initial_fuel_lb:
        assert confusion["false prune"] == 0
        assert all(i.startswith("M0.50") and "_pk3_" in i for i in wrong), wrong
    else:
        assert not wrong, f"{confusion}: {wrong}"
    assert confusion["pruned, infeasible"] >= 8  # M0.5 / 4 g at least


def test_documented_pitch_law_inverts_jsbsims_fcs(ftplan_settings):
    """stick_needed (the control law read off f16.xml) recovers the stick JSBSim's own FCS
    was given, from the stabilator, alpha, pitch rate and load factor it produced."""
    from ftplan.sim.f16 import F16

    ac = ftplan_settings.aircraft
    for mach, stick in ((0.6, -0.5), (0.8, -0.3), (0.7, 0.2)):
        f16 = F16(15000.0, mach, 5000.0)
        trim_stick = f16.stick
        for _ in range(240):  # 2 s: the stabilator's rate limit settles
            f16.set_controls(stick, f16.throttle)
            f16.run()
        got = stick_needed(
            ac.pitch_authority,
            ac.stabilator_limit_rad,
            np.array(f16["fcs/elevator-pos-rad"]),
            np.array(f16["aero/alpha-rad"]),
            np.array(f16["velocities/q-aero-rad_sec"]),
            np.array(f16["accelerations/Nz"]),
        )
        # the frozen integrator of the g-loop (its 1 g trim value, ~-0.02) is the residual
        assert float(got) == pytest.approx(stick, abs=0.05), (mach, stick, trim_stick)


# --------------------------------------------------------------------------- planners


def _problem(ftplan_settings, pruned):
    rng = np.random.default_rng(0)
    a, n = 6, 20
    dvar = rng.uniform(0, 1e-4, (a, n))
    dvar[2] *= 20  # the pruned one is by far the most informative
    return SearchProblem(
        dvar,
        np.full(n, 1e-3),
        np.full(n, 1 / n),
        np.full(a, 40.0),
        np.array([0.5, 0.6, 0.7, 0.8, 0.9, 1.0]),
        np.full(a, 2.0),
        SearchSettings.from_settings(ftplan_settings),
        pruned=pruned,
    )


def _cands(problem):
    from ftplan.maneuvers.synthesis import Candidate

    return [
        Candidate(
            Maneuver(mach=m, gdot_up=0.5, gdot_down=-0.5, g_peak=2, g_min=-1), None, 40, 20, 2
        )
        for m in problem.action_mach
    ]


@pytest.mark.parametrize("policy", ["greedy", "mcts", "lookahead"])
def test_a_pruned_candidate_is_never_chosen(ftplan_settings, policy):
    s = dataclasses.replace(
        ftplan_settings, mcts=dataclasses.replace(ftplan_settings.mcts, simulations=300)
    )
    free = _problem(s, None)
    cands = _cands(free)
    state = PlanningState(mach=0.7, fuel_remaining_lb=4000.0)
    planner = make_planner(policy, s, seed=1)
    assert planner.choose(free, state, cands).index == 2  # chosen when allowed
    problem = _problem(s, {2: "4 g is beyond the 3.0 g full aft stick holds at M0.70"})
    r = planner.choose(problem, state, cands)
    assert r.index != 2 and r.rationale.best != cands[2].maneuver.id
    assert np.isneginf(problem.reward_terms(problem.var_root, 4000.0, 0.7)["total"][2])
    why = r.rationale
    assert [p.id for p in why.pruned] == [cands[2].maneuver.id]
    assert "3.0 g full aft stick" in why.pruned[0].reason and "1 pruned" in why_line(why)
    assert Rationale.from_dict(json.loads(json.dumps(why.to_dict()))) == why


@pytest.mark.parametrize("policy", ["greedy", "fixed"])
def test_the_rank_counts_only_the_candidates_the_planner_could_choose(ftplan_settings, policy):
    """The most informative candidate is pruned: the chosen card's J_acq rank is among the 5
    flyable ones (counted here from the scores), the pruned one has none, and the card says
    how many were pruned, in the CLI/cockpit why panel and in card.yaml's line alike."""
    from ftplan.planners.fixed import FixedCard, FixedPlanner
    from ftplan.presentation import why_of

    problem = _problem(ftplan_settings, {2: "4 g is beyond the 3.0 g full aft stick holds"})
    cands = _cands(problem)
    state = PlanningState(mach=0.7, fuel_remaining_lb=4000.0)
    if policy == "fixed":  # the card flies the pruned candidate, then another
        planner = FixedPlanner(
            SearchSettings.from_settings(ftplan_settings),
            FixedCard((cands[2].maneuver, cands[4].maneuver)),
        )
    else:
        planner = make_planner(policy, ftplan_settings, seed=1)
    r = planner.choose(problem, state, cands).rationale
    scores = {c.id: c.j_acq for c in r.candidates}
    flyable = {k: v for k, v in scores.items() if k != cands[2].maneuver.id}
    assert len(flyable) == 5 and max(scores, key=scores.get) == cands[2].maneuver.id

    def rank(mid: str) -> str:
        if mid not in flyable:
            return "pruned"
        return f"{1 + sum(v > flyable[mid] for v in flyable.values())}/5"

    why = why_of(r, r.best)
    rows = dict((label, (a, b)) for label, a, b in why.rows)
    note = "rank among the 5 flyable; 1 pruned as infeasible"
    if policy == "fixed":
        assert rows["rank"][0] == "pruned" and "(pruned)" in why_line(r)
        assert why.notes[-2].startswith("WARNING predicted infeasible: 4 g")
        assert why.notes[-1] == note and why_line(r).endswith(note)
        r = planner.choose(problem, dataclasses.replace(state, step=1), cands).rationale
        why = why_of(r, r.best)
        rows = dict((label, (a, b)) for label, a, b in why.rows)
    assert rows["rank"][0] == rank(r.best)
    assert f"(rank {rank(r.best)})" in why_line(r)
    assert rows["rank"][1] == rank(r.runner_up) and "/6" not in why_line(r)
    assert any(n.startswith(note + " (e.g. ") for n in why.notes)


def test_fixed_card_flies_a_pruned_card_and_warns(ftplan_settings):
    problem = _problem(ftplan_settings, {2: "4 g is beyond the 3.0 g full aft stick holds"})
    cands = _cands(problem)
    from ftplan.planners.fixed import FixedCard, FixedPlanner

    planner = FixedPlanner(
        SearchSettings.from_settings(ftplan_settings), FixedCard((cands[2].maneuver,))
    )
    r = planner.choose(problem, PlanningState(mach=0.7, fuel_remaining_lb=4000.0), cands)
    assert r.index == 2 and r.rationale.warning.startswith("4 g is beyond")
    assert "WARNING predicted infeasible: 4 g" in why_line(r.rationale)
    assert Rationale.from_dict(json.loads(json.dumps(r.rationale.to_dict()))) == r.rationale


def test_nothing_pruned_is_the_papers_search(ftplan_settings):
    a, b = _problem(ftplan_settings, None), _problem(ftplan_settings, {})
    ta = a.reward_terms(a.var_root, 4000.0, 0.7)["total"]
    assert np.array_equal(ta, b.reward_terms(b.var_root, 4000.0, 0.7)["total"])
    planner = make_planner("greedy", ftplan_settings)
    d = planner.choose(a, PlanningState(mach=0.7, fuel_remaining_lb=4000.0), _cands(a))
    assert "pruned" not in d.rationale.to_dict() and "warning" not in d.rationale.to_dict()
    assert not load_settings(profile="paper").feasibility.prune


# --------------------------------------------------------------------------- the cycle


@pytest.fixture(scope="module")
def fitted_ftplan(tmp_path_factory, ftplan_settings):
    """An ftplan-profile sortie with its baseline flown on the stand-in and fitted."""
    from ftplan import cycle
    from ftplan.sortie.folder import Sortie
    from ftplan.sources import make_standin

    s = dataclasses.replace(
        ftplan_settings,
        planner_maneuvers=1,
        mcts=dataclasses.replace(ftplan_settings.mcts, simulations=400),
        # the fixed card's first maneuver: the paper's M0.5 / 4 g (Table I, a7)
        fixed_card=(Maneuver(mach=0.5, gdot_up=1.5, gdot_down=-1.5, g_peak=4.0, g_min=-0.5),),
    )
    path = tmp_path_factory.mktemp("feas") / "fitted"
    sortie = Sortie.create(path, "greedy", s, seed=5, source="sim")
    standin = make_standin(sortie, seed=5)
    for _ in range(3):
        card = cycle.next_card(sortie)
        standin.transition(card.maneuver)
        rec = cycle.begin_recording(sortie, source="sim")
        standin.fly(card.maneuver, send=rec.write)
        rec.close("complete")
        cycle.update(sortie)
    cycle.fit_baseline(sortie)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["greedy", "mcts", "lookahead", "fixed"])
def test_plan_prunes_and_records_why(fitted_ftplan, tmp_path, policy):
    import yaml
    from typer.testing import CliRunner

    from ftplan.cli import app

    dest = tmp_path / policy
    shutil.copytree(fitted_ftplan, dest)
    meta = yaml.safe_load((dest / "sortie.yaml").read_text())
    (dest / "sortie.yaml").write_text(yaml.safe_dump({**meta, "policy": policy}))
    r = CliRunner().invoke(app, ["plan", str(dest), "--json"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    card = json.loads(r.stdout)
    rationale = json.loads((dest / "plans" / "04" / "rationale.json").read_text())
    pruned = {p["id"]: p["reason"] for p in rationale["pruned"]}
    m05_4g = {m.id for m in _table_ii(load_settings(profile="ftplan"))}
    m05_4g = {i for i in m05_4g if i.startswith("M0.50") and "_pk4_" in i}
    assert m05_4g <= set(pruned) and all("full aft stick" in pruned[i] for i in m05_4g)
    assert card["pruned"] == rationale["pruned"]
    if policy == "fixed":  # flown as written, with the warning on the card and the debrief
        assert rationale["best"] in pruned and "full aft stick" in rationale["warning"]
        assert "WARNING predicted infeasible" in card["rationale"]
        from ftplan import cycle
        from ftplan.sortie.folder import Sortie
        from ftplan.sources import make_standin

        sortie = Sortie.load(dest)
        standin = make_standin(sortie, seed=5)
        m = cycle.next_card(sortie).maneuver
        standin.transition(m)
        rec = cycle.begin_recording(sortie, source="sim")
        flown = standin.fly(m, send=rec.write)
        rec.close("complete")
        assert not flown.peak_reached  # the stand-in agrees: M0.5 tops out near 3.1 g
        d = cycle.update(sortie, accept_partial=True)
        assert d.predicted_infeasible == rationale["warning"]
        assert yaml.safe_load(sortie.slots()[-1].debrief_path.read_text())["predicted_infeasible"]
    else:
        assert rationale["best"] not in pruned and "pruned as infeasible" in card["rationale"]
        chosen = next(c for c in rationale["candidates"] if c["id"] == rationale["best"])
        assert chosen["reward"] is not None
    assert all(
        c["reward"] is None for c in rationale["candidates"] if c["id"] in pruned
    )  # -inf: the budget's path


def test_structural_limits_prune_without_a_control_law(ftplan_settings, baseline_models):
    """An aircraft without a documented pitch law (the T-38) is pruned by its limits alone."""
    ac = dataclasses.replace(ftplan_settings.aircraft, pitch_authority=None)
    s = dataclasses.replace(ftplan_settings, aircraft=ac)
    w = ac.zero_fuel_weight_lb + 5000.0
    over = Maneuver(mach=0.5, gdot_up=0.5, gdot_down=-0.5, g_peak=10.0, g_min=-1.0)
    v = assess(synthesize(over, baseline_models, s, w), baseline_models, s, w)
    assert v.reasons == ("g_peak 10 g exceeds the load limit 9 g",) and v.reach_g is None
    m = Maneuver(mach=0.5, gdot_up=0.5, gdot_down=-0.5, g_peak=4.0, g_min=-1.0)
    assert assess(synthesize(m, baseline_models, s, w), baseline_models, s, w).ok
