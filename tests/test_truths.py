"""The truth zoo (configs/truths/): each overlay changes the aircraft the stand-in flies and the
grid truth it is scored on alike, by exactly what its YAML says.

Oracles: (1) the stock f16.xml tables, parsed here with ElementTree and interpolated with numpy,
give the Cm change each overlay must make at any state; (2) in a trimmed steady pull-up the
flying aircraft's own aero pitch moment (JSBSim's moments/m-aero-lbsft) must equal the truth
oracle's Cm at that state, and balance the engine's moment (steady: no pitching acceleration).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import jsbsim
import numpy as np
import pytest

from ftplan.core.errors import ConfigError
from ftplan.settings import load_settings
from ftplan.sim.truths import (
    NOMINAL,
    Truth,
    load_truth,
    overlay_xml,
    parse_truths,
    read_snapshot,
    truth_from_mapping,
    truth_names,
)

STOCK = Path(jsbsim.get_default_root_dir()) / "aircraft" / "f16" / "f16.xml"
MEMBERS = [n for n in truth_names() if n != "nominal"]


def _stock_table(name: str) -> np.ndarray:
    root = ET.parse(STOCK).getroot()
    for f in root.iter("function"):
        if f.get("name") == name:
            text = f.find(".//tableData").text
            return [[float(v) for v in line.split()] for line in text.strip().splitlines()]
    raise AssertionError(name)


def _cmdh(alpha: float, de: float, t: list[list[float]]) -> float:
    """Bilinear, clamped at the ends (JSBSim's table lookup)."""
    cols = np.array(t[0])
    body = np.array(t[1:])
    along_alpha = [np.interp(alpha, body[:, 0], body[:, j + 1]) for j in range(cols.size)]
    return float(np.interp(de, cols, along_alpha))


def expected_delta_cm(t: Truth, state: np.ndarray, ci2vel: float) -> float:
    """Cm(overlay) - Cm(stock) at a state, from the stock tables and the documented overlay
    semantics (ftplan/sim/truths.py docstring); forces, hence the moment transfer, unchanged."""
    mach, _rho, _qbar, _p, q, _r, alpha, de = state
    cmq = np.array(_stock_table("aero/coefficient/Cmq"))
    cmdh = _stock_table("aero/coefficient/CmDh")
    cma = np.array(_stock_table("aero/coefficient/Cma_M"))
    d = (t.cmq_scale - 1.0) * np.interp(alpha, cmq[:, 0], cmq[:, 1]) * ci2vel * q
    d += (t.cmde_scale - 1.0) * (_cmdh(alpha, de, cmdh) - _cmdh(alpha, 0.0, cmdh))
    src = np.array(t.cma_mach_table) if t.cma_mach_table else cma
    new = t.cma_mach_scale * np.interp(mach - t.cma_mach_shift, src[:, 0], src[:, 1])
    d += alpha * (new - np.interp(mach, cma[:, 0], cma[:, 1]))
    return float(d + t.cm0_offset)


def test_nominal_overlay_is_the_stock_file_and_members_load():
    stock = STOCK.read_text()
    assert overlay_xml(stock, NOMINAL) == stock
    zoo = [load_truth(n) for n in MEMBERS]
    assert len(zoo) >= 4 and all(not t.is_nominal for t in zoo)
    assert len({t.digest() for t in zoo}) == len(zoo)  # no two members are the same aircraft
    roles = {t.role for t in zoo}
    assert roles == {"development", "measurement"}
    measured = [t for t in zoo if t.role == "measurement"]
    # the four kinds are all held out: Cma_M, Cmq, Cm_de, Cm0
    assert any(t.cma_mach_scale != 1 or t.cma_mach_shift != 0 for t in measured)
    assert any(t.cmq_scale != 1 for t in measured)
    assert any(t.cmde_scale != 1 for t in measured)
    assert any(t.cm0_offset != 0 for t in measured)
    assert [t.name for t in parse_truths("nominal, cmq-minus30,nominal")] == [
        "nominal",
        "cmq-minus30",
    ]


@pytest.mark.parametrize(
    ("data", "problem"),
    [
        ({"name": "x", "cmq_scale": "big"}, "cmq_scale: expected a number"),
        ({"name": "x", "cmde_scale": 0.0}, "cmde_scale: 0.0 is outside"),
        ({"name": "x", "tail": 1}, "unknown field(s) tail"),
        ({"name": "../x"}, "name:"),
        ({"name": "x", "role": "secret"}, "role:"),
        ({"name": "nominal", "cm0_offset": 0.01}, "name: 'nominal' is the stock aircraft"),
        ({"name": "x", "cma_mach_table": [[0.9, 0.0], [0.8, 0.1]]}, "increasing Mach"),
    ],
)
def test_bad_overlays_are_one_line_errors(data, problem):
    with pytest.raises(ConfigError, match="t.yaml: ") as e:
        truth_from_mapping(data, "t.yaml")
    assert problem in str(e.value) and "\n" not in str(e.value)


def test_unknown_truth_names_the_choices():
    with pytest.raises(ConfigError, match="unknown truth 'nope': choose from nominal, "):
        parse_truths("nominal,nope")


@pytest.mark.parametrize("name", MEMBERS)
def test_grid_truth_follows_the_overlay(name):
    """truth.true_cm on the overlay minus the stock aircraft's = the tables' change (oracle 1),
    at random states inside the tables (alpha, de, Mach 0.5-1.0, pitch rate)."""
    from ftplan.sim.truth import CmOracle

    t = load_truth(name)
    settings = load_settings()
    fuel, alt = settings.flight.initial_fuel_lb, settings.flight.reference_altitude_ft
    stock, over = CmOracle(fuel, alt), CmOracle(fuel, alt, t)
    rng = np.random.default_rng(22)
    for _ in range(12):
        mach = rng.uniform(0.5, 1.0)
        state = np.array(
            [mach, 0.0014, 500.0, 0.0, rng.uniform(-0.3, 0.3), 0.0,
             rng.uniform(-0.1, 0.4), rng.uniform(-0.4, 0.4)]
        )  # fmt: skip
        base = stock.cm(state)
        ci2vel = stock.fdm["aero/ci2vel"]
        got = over.cm(state) - base
        assert got == pytest.approx(expected_delta_cm(t, state, ci2vel), abs=1e-6)


def test_truth_of_the_flown_aircraft_at_a_steady_pullup():
    """Oracle 2: trimmed steady pull-ups on overlays, at Mach numbers where they differ from
    stock: the flying F-16's own Cm (its m-aero) is the truth's Cm at that state, and the engine
    moment balances it; the trim itself moved, so the aircraft flew the overlay."""
    from ftplan.sim.f16 import initial_conditions, new_exec, quiet
    from ftplan.sim.truth import true_cm

    settings = load_settings()
    for name, mach in (("cm0-plus", 0.7), ("pitchdown-early", 0.85), ("cmde-minus20", 0.9)):
        t = load_truth(name)
        de = {}
        for truth in (NOMINAL, t):
            fdm = new_exec(truth)
            initial_conditions(fdm, 15000.0, mach, settings.flight.initial_fuel_lb)
            fdm["ic/targetNlf"] = 2.0
            with quiet():  # the pull-up trim prints its report
                fdm["simulation/do_simple_trim"] = 3
            qsc = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"] * fdm["metrics/cbarw-ft"]
            flown = fdm["moments/m-aero-lbsft"] / qsc
            state = np.array(
                [fdm[p] for p in ("velocities/mach", "atmosphere/rho-slugs_ft3",
                                  "aero/qbar-psf", "velocities/p-rad_sec",
                                  "velocities/q-rad_sec", "velocities/r-rad_sec",
                                  "aero/alpha-rad", "fcs/elevator-pos-rad")]
            )  # fmt: skip
            assert true_cm(state, settings, truth)[0] == pytest.approx(flown, abs=2e-6), name
            assert flown == pytest.approx(-fdm["moments/m-prop-lbsft"] / qsc, abs=1e-6), name
            if truth is t:  # the stock truth would score this aircraft wrongly
                assert abs(true_cm(state, settings, NOMINAL)[0] - flown) > 4e-3, name
            de[truth.name] = fdm["fcs/elevator-pos-rad"]
        assert abs(de[name] - de["nominal"]) > 1e-3, name


def test_sortie_records_its_truth(tmp_path):
    """sortie.yaml names the truth, truth.yaml holds it, and the grid truth is computed on it."""
    from ftplan.sim.truths import sortie_truth
    from ftplan.sortie.data import grid_truth
    from ftplan.sortie.folder import Sortie

    settings = load_settings()
    t = load_truth("cm0-plus")
    s = Sortie.create(tmp_path / "s", "fixed", settings, seed=3, source="sim", truth=t)
    again = Sortie.load(tmp_path / "s")
    assert again.truth_name == "cm0-plus" and sortie_truth(again) == t
    n = Sortie.create(tmp_path / "n", "fixed", settings, seed=3, source="sim")
    assert n.truth_name == "nominal" and not (tmp_path / "n" / "truth.yaml").exists()
    grid = np.array([[0.8, 0.0014, 600.0, 0.0, 0.0, 0.0, 0.05, -0.02]])
    assert grid_truth(s, grid) - grid_truth(n, grid) == pytest.approx([0.01], abs=1e-12)
    (tmp_path / "s" / "truth.yaml").unlink()
    with pytest.raises(ConfigError, match="truth.yaml: missing: sortie.yaml names truth"):
        read_snapshot(tmp_path / "s", "cm0-plus")


def test_campaign_jobs_cross_truths(tmp_path):
    from ftplan.campaign.run import jobs_for

    zoo = parse_truths("nominal,cmq-minus30")
    jobs = jobs_for(tmp_path, ["fixed", "greedy"], 2, 9100, None, 1, truths=zoo)
    names = sorted(Path(j.path).name for j in jobs)
    assert names[:2] == ["ftplan-cmq-minus30-fixed-00", "ftplan-cmq-minus30-fixed-01"]
    assert len(jobs) == 8 and {j.truth.name for j in jobs} == {"nominal", "cmq-minus30"}
    # the same seeds on every truth: the pilot's noise is paired across the aircraft
    seeds = {(j.truth.name, j.policy): set() for j in jobs}
    for j in jobs:
        seeds[j.truth.name, j.policy].add(j.seed)
    assert set(map(frozenset, seeds.values())) == {frozenset({9100, 9101})}
    plain = jobs_for(tmp_path, ["fixed"], 1, 0, None, 1)  # without --truths: names as before
    assert [Path(j.path).name for j in plain] == ["ftplan-fixed-00"] and plain[0].truth is None


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_campaign_over_truths_end_to_end(tmp_path):
    """campaign --truths flies each cell on each truth, the report groups by truth, and each
    sortie's stored grid truth (what its true RMSE and coverage are scored on) is its own."""
    import json

    from typer.testing import CliRunner

    from ftplan.cli import app
    from ftplan.sim.truth import true_cm
    from ftplan.sortie.folder import Sortie

    out = tmp_path / "zoo"
    args = ["campaign", str(out), "--truths", "nominal,cm0-plus", "--policies", "fixed",
            "--runs", "1", "--planner-maneuvers", "1", "--workers", "2", "--json"]  # fmt: skip
    r = CliRunner().invoke(app, args, catch_exceptions=False)
    assert r.exit_code == 0, r.stdout + r.stderr
    rep = json.loads(r.stdout)
    assert set(rep["policies"]) == {"ftplan/fixed", "ftplan on cm0-plus/fixed"}
    by_truth = {s["truth"]: s for s in rep["sorties"]}
    assert by_truth["cm0-plus"]["name"] == "ftplan-cm0-plus-fixed-00"
    for name, s in by_truth.items():
        sortie = Sortie.load(out / s["name"])
        assert sortie.truth_name == name
        state = sortie.model.load()
        other = "nominal" if name == "cm0-plus" else "cm0-plus"
        own = true_cm(state.grid, sortie.settings, load_truth(name))
        assert np.allclose(state.true_cm, own)  # the stored grid truth is its own
        wrong = true_cm(state.grid, sortie.settings, load_truth(other))
        assert np.abs(own - wrong).mean() == pytest.approx(0.01, abs=1e-9)
    r2 = CliRunner().invoke(app, ["report", str(out), "--json"], catch_exceptions=False)
    assert json.loads(r2.stdout)["policies"] == rep["policies"]
