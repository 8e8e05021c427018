"""Metrics against hand computations; Welch against the hand formula and the paper's p-value."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy import stats

from ftplan.evaluation.metrics import (
    SortieMetrics,
    delta_u,
    mean_sd,
    per_fuel,
    weighted_rmse,
    welch_from_stats,
    welch_greater,
)
from ftplan.planners.acquisition import weighted_uncertainty


def test_delta_u_by_hand():
    # U_0 = 2.0, then U = 1.5, 1.2, 1.1 -> dU = 0.25, 0.15, 0.05, total 0.45 = (2.0 - 1.1) / 2.0
    du = delta_u(2.0, [1.5, 1.2, 1.1])
    assert du == pytest.approx([0.25, 0.15, 0.05])
    assert sum(du) == pytest.approx((2.0 - 1.1) / 2.0)


def test_paper_table_iii_per_fuel_definition():
    # facts.md section 1: Table III is consistent with dU/fuel = dU_tot / fuel_lb
    assert per_fuel(0.342, 753.0) == pytest.approx(4.54e-4, abs=5e-7)
    assert per_fuel(0.317, 929.0) == pytest.approx(3.41e-4, abs=5e-7)
    assert per_fuel(0.358, 1667.0) == pytest.approx(2.15e-4, abs=5e-7)
    assert math.isnan(per_fuel(0.3, 0.0))


def test_weighted_uncertainty_and_rmse():
    var = np.array([1.0, 4.0, 9.0])
    w = np.array([0.5, 0.25, 0.25])
    assert weighted_uncertainty(var, w) == pytest.approx(0.5 + 1.0 + 2.25)
    mu, truth = np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.0, 3.0])
    assert weighted_rmse(mu, truth, np.full(3, 1 / 3)) == pytest.approx(math.sqrt(4 / 3))


def test_sortie_metrics_aggregates():
    m = SortieMetrics(
        name="s",
        policy="mcts",
        source="sim",
        u0=1.0,
        u=(0.8, 0.7),
        fuel=(100.0, 150.0),
        labels=("a", "b"),
        tracking_rms_g=(0.02, 0.03),
        true_rmse=(0.05, 0.04, 0.03),
    )
    assert m.du == pytest.approx([0.2, 0.1])
    assert m.cum_du == pytest.approx([0.2, 0.3])
    assert m.du_tot == pytest.approx(0.3)
    assert m.fuel_lb == 250.0
    assert m.du_per_fuel == pytest.approx(0.3 / 250.0)
    assert m.final_true_rmse == 0.03 and m.has_truth


def test_mean_sd_is_sample_sd():
    assert mean_sd([1.0, 2.0, 3.0, 4.0]) == pytest.approx((2.5, math.sqrt(5 / 3)))


def test_welch_matches_hand_formula():
    rng = np.random.default_rng(1)
    a, b = rng.normal(1.0, 0.3, 8), rng.normal(0.8, 0.6, 8)
    res = welch_greater(a, b)
    va, vb = a.var(ddof=1) / 8, b.var(ddof=1) / 8
    t = (a.mean() - b.mean()) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / 7 + vb**2 / 7)
    assert res.t == pytest.approx(t)
    assert res.df == pytest.approx(df)
    assert res.p == pytest.approx(1.0 - stats.t.cdf(t, df))
    summary = welch_from_stats(a.mean(), a.std(ddof=1), 8, b.mean(), b.std(ddof=1), 8)
    assert summary.p == pytest.approx(res.p)


def test_welch_reproduces_paper_mcts_vs_greedy():
    # Sec. V: "MCTS-wIVR significantly outperforms Greedy-wIVR (p = 0.034)" for dU_tot,
    # from Table III: 0.342 (26) vs 0.317 (25), n = 8 each.
    res = welch_from_stats(0.342, 0.026, 8, 0.317, 0.025, 8)
    assert res.p == pytest.approx(0.034, abs=0.002)


def test_welch_undefined_cases_are_nan():
    assert math.isnan(welch_greater([1.0], [0.0, 1.0]).p)
    assert math.isnan(welch_greater([1.0, 1.0], [0.0, 0.0]).p)


def _fake(policy: str, i: int, du: list[float], fuel: list[float]) -> SortieMetrics:
    u, cur = [], 1.0
    for d in du:
        cur -= d
        u.append(cur)
    return SortieMetrics(
        name=f"{policy}-{i}",
        policy=policy,
        source="xplane",  # no truth: RMSE stays None
        u0=1.0,
        u=tuple(u),
        fuel=tuple(fuel),
        labels=tuple("c" for _ in du),
        tracking_rms_g=tuple(0.05 for _ in du),
        true_rmse=tuple(None for _ in range(len(du) + 1)),
    )


def test_summary_json_structure_and_welch_pairs(tmp_path):
    from ftplan.report import cumulative_ascii, summarize, write_figures

    ms = [_fake("mcts", i, [0.1 + 0.01 * i, 0.05], [100.0, 90.0 + i]) for i in range(3)]
    ms += [_fake("fixed", i, [0.05, 0.02 + 0.01 * i], [300.0, 200.0 + 5 * i]) for i in range(3)]
    s = summarize(ms)
    assert set(s) >= {"policies", "welch", "sorties"}
    row = s["policies"]["mcts"]
    for k in ("n", "dU_tot_mean", "dU_tot_sd", "dU_per_fuel_mean", "dU_per_fuel_sd", "fuel_mean",
              "fuel_sd", "true_rmse_mean"):  # fmt: skip
        assert k in row
    tots = [0.15, 0.16, 0.17]
    assert row["n"] == 3 and row["dU_tot_mean"] == pytest.approx(np.mean(tots))
    assert row["dU_tot_sd"] == pytest.approx(np.std(tots, ddof=1))
    per_fuel = [t / (190.0 + i) for i, t in enumerate(tots)]  # each run's own ratio, then mean
    assert row["dU_per_fuel_mean"] == pytest.approx(np.mean(per_fuel), rel=1e-12)
    assert row["dU_per_fuel_mean"] != pytest.approx(np.mean(tots) / 191.0, rel=1e-12)
    assert row["true_rmse_mean"] is None  # X-Plane sorties: no truth
    assert row["cum_dU_mean"] == pytest.approx([0.11, 0.16])
    pairs = {(w["a"], w["b"], w["metric"]) for w in s["welch"]}
    assert ("mcts", "fixed", "dU_per_fuel") in pairs and ("fixed", "mcts", "dU_per_fuel") in pairs
    w = next(w for w in s["welch"] if (w["a"], w["b"], w["metric"]) == ("mcts", "fixed", "dU_tot"))
    ref = stats.ttest_ind(tots, [0.07, 0.08, 0.09], equal_var=False, alternative="greater")
    assert w["p"] == pytest.approx(ref.pvalue)
    json.dumps(s, allow_nan=False)  # strictly JSON: no NaN
    art = cumulative_ascii(s)
    assert "M = MCTS-wIVR" in art and "F = Fixed card" in art
    paths = write_figures(s, tmp_path / "fig")
    assert [p.name for p in paths] == [
        "cumulative_dU.png",
        "cumulative_dU.svg",
        "rmse_vs_fuel.png",
        "rmse_vs_fuel.svg",
    ]
    assert paths[0].read_bytes()[:4] == b"\x89PNG" and b"<svg" in paths[1].read_bytes()[:500]


def test_fuel_curves_profiles_and_truth_metrics_by_hand(tmp_path):
    from ftplan.report import fuel_curves, summarize, write_figures

    def sortie(policy, profile, fuel, rmse, labels):
        u = [1.0 - 0.1 * (i + 1) for i in range(len(fuel))]
        return SortieMetrics(
            name=f"{profile}-{policy}",
            policy=policy,
            source="sim",
            u0=1.0,
            u=tuple(u),
            fuel=tuple(fuel),
            labels=tuple(labels),
            tracking_rms_g=tuple(0.05 for _ in fuel),
            true_rmse=tuple(rmse),
            profile=profile,
        )

    a = sortie("greedy", "ftplan", [30.0, 30.0], [0.05, 0.04, 0.03], ["x", "x"])
    b = sortie("greedy", "ftplan", [60.0], [0.05, 0.02], ["y"])
    assert a.rmse_reduction_per_lb == pytest.approx(0.02 / 60.0) and a.distinct_cards == 1
    c = fuel_curves([a, b])
    assert c["fuel_axis"] == [0.0, 25.0, 50.0]  # up to the smaller total (60 lb) of the two
    # a: 0.05 until 30 lb, 0.04 until 60; b: 0.05 until 60 -> step-wise, then averaged
    assert c["rmse_vs_fuel_mean"] == pytest.approx([0.05, 0.05, 0.045])
    assert c["U_vs_fuel_mean"] == pytest.approx([1.0, 1.0, 0.95])
    p = sortie("greedy", "paper", [60.0], [0.05, 0.05], ["z"])
    f = sortie("fixed", "paper", [60.0], [0.05, 0.05], ["z"])
    bf = dataclasses.replace(f, fuel_budget_lb=1500.0)
    s = summarize([a, b, p, f, bf])
    assert list(s["policies"]) == [
        "ftplan/greedy",
        "paper/greedy",
        "paper/fixed",
        "paper 1500 lb/fixed",
    ]
    row = s["policies"]["ftplan/greedy"]
    assert row["name"] == "Greedy-wIVR [ftplan]" and row["cards_mean"] == pytest.approx(1.5)
    assert row["distinct_cards_mean"] == pytest.approx(1.0)
    assert s["policies"]["paper 1500 lb/fixed"]["name"] == "Fixed card [paper 1500 lb]"
    # compared: policies under one setting, and one policy across settings; nothing else
    assert {(w["a"], w["b"]) for w in s["welch"]} == {
        ("ftplan/greedy", "paper/greedy"),
        ("paper/greedy", "ftplan/greedy"),
        ("paper/greedy", "paper/fixed"),
        ("paper/fixed", "paper/greedy"),
        ("paper/fixed", "paper 1500 lb/fixed"),
        ("paper 1500 lb/fixed", "paper/fixed"),
    }
    assert write_figures(s, tmp_path)[2].read_bytes()[:4] == b"\x89PNG"


def test_figures_with_no_planned_maneuvers_warn_nothing(tmp_path):
    # only the baseline flown: no curves, and matplotlib's "No artists with labels" warning
    # went to stderr under an otherwise clean report
    import warnings

    from ftplan.report import write_figures

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        summary = {"policies": {"mcts": {"n": 1, "cum_dU_mean": [], "cum_dU_sd": []}}}
        paths = write_figures(summary, tmp_path)
    # the figure files are still written, and are real images
    assert {p.suffix for p in paths} == {".png", ".svg"}
    for p in paths:
        assert p.parent == tmp_path and p.stat().st_size > 1000
    png = next(p for p in paths if p.suffix == ".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_example_sortie_reports():
    """sorties/example (an MCTS sortie flown on the stand-in) loads and reports as committed."""
    from pathlib import Path

    from ftplan.report import build_report

    example = Path(__file__).resolve().parent.parent / "sorties" / "example"
    rep = build_report([example])
    (m,) = rep.metrics
    assert m.policy == "mcts" and m.k == 7 and m.has_truth
    assert m.du_tot == pytest.approx(sum(m.du)) and 0 < m.du_tot < 1
    assert m.fuel_lb > 0 and m.du_per_fuel == pytest.approx(m.du_tot / m.fuel_lb)
    assert "total" in rep.text()


def test_folder_of_sorties_skips_unfitted_ones(tmp_path, settings):
    import shutil
    from pathlib import Path

    from ftplan.report import build_report
    from ftplan.sortie.folder import Sortie

    shutil.copytree(Path(__file__).resolve().parent.parent / "sorties" / "example", tmp_path / "a")
    Sortie.create(tmp_path / "b", "greedy", settings)
    rep = build_report([tmp_path])
    assert [m.name for m in rep.metrics] == ["a"]
    assert len(rep.skipped) == 1 and rep.skipped[0].startswith("b:")
    assert rep.summary["skipped"] == list(rep.skipped)


def test_tracking_error_recovers_pilot_delay_and_offset(settings):
    from ftplan.maneuvers.profile import commanded_g
    from ftplan.sortie.debrief import count_gaps, tracking_error

    m = settings.baseline[1]
    t = np.arange(0.0, 20.0, 0.2) + 100.0  # the recording's clock starts anywhere
    flown = commanded_g(m, settings.flight, t - 100.0 - 1.4) + 0.05  # 1.4 s late, 0.05 g high
    tr = tracking_error(m, settings.flight, t, flown)
    assert tr.lag_s == pytest.approx(1.4, abs=1e-9)
    assert tr.rms_g == pytest.approx(0.05, abs=1e-9) and tr.max_g == pytest.approx(0.05, abs=1e-9)
    assert count_gaps(np.delete(t, [10, 11, 40]), settings.flight.sample_rate_hz) == 2


def test_tracking_error_finds_a_late_pull_in_a_long_recording(settings):
    from ftplan.maneuvers.profile import commanded_g
    from ftplan.sortie.debrief import tracking_error

    m = settings.baseline[0]
    t = np.arange(0.0, 40.0, 0.2)  # recording started 12 s before the pilot's card began
    flown = commanded_g(m, settings.flight, t - 12.0)
    tr = tracking_error(m, settings.flight, t, flown)
    assert tr.lag_s == pytest.approx(12.0, abs=1e-9) and tr.rms_g == pytest.approx(0.0, abs=1e-9)


def test_two_profiles_group_by_profile_and_policy():
    import dataclasses

    from ftplan.report import cumulative_ascii, summarize

    def fake(profile, policy, i, cov):
        m = _fake(policy, i, [0.1, 0.05], [100.0, 90.0 + i])
        cal = tuple({"coverage_2sigma": c, "nlpd": -1.0} for c in cov)
        return dataclasses.replace(m, profile=profile, calibration=cal, name=f"{profile}-{m.name}")

    ms = [fake(p, q, i, (0.4 + 0.1 * i, 0.5, 0.6 + 0.1 * i)) for p in ("ftplan", "paper")
          for q in ("fixed", "mcts") for i in range(2)]  # fmt: skip
    s = summarize(ms)
    assert set(s["policies"]) == {"paper/mcts", "paper/fixed", "ftplan/mcts", "ftplan/fixed"}
    row = s["policies"]["ftplan/fixed"]
    assert row["n"] == 2
    assert row["coverage_base_mean"] == pytest.approx(0.45)
    assert row["coverage_end_mean"] == pytest.approx(0.65)
    pairs = {(w["a"], w["b"]) for w in s["welch"]}
    assert ("paper/mcts", "ftplan/mcts") in pairs and ("ftplan/mcts", "ftplan/fixed") in pairs
    assert ("paper/mcts", "ftplan/fixed") not in pairs  # neither profile nor policy shared
    art = cumulative_ascii(s)
    assert "MCTS-wIVR [paper]" in art and "Fixed card [ftplan]" in art


def test_equal_fuel_metrics_credit_no_early_stop_by_hand():
    """A sortie stopped early (e.g. by the card cap) is judged at the fuel every sortie of its
    setting spent: F = the least total, X(F) after the last card finished within F."""
    from ftplan.report import summarize

    def sortie(policy, i, fuel, rmse, step=0.1):
        return SortieMetrics(
            name=f"{policy}-{i}", policy=policy, source="sim", u0=1.0,
            u=tuple(1.0 - step * (k + 1) for k in range(len(fuel))), fuel=tuple(fuel),
            labels=tuple(f"c{k}" for k in range(len(fuel))),
            tracking_rms_g=tuple(0.05 for _ in fuel), true_rmse=tuple(rmse),
        )  # fmt: skip

    deep = [sortie("mcts", i, [40.0, 40.0, 40.0 + i],
                   [0.05, 0.03, 0.02 - 0.001 * i, 0.019 - 0.0005 * i],
                   step=0.1 + 0.002 * i) for i in range(2)]  # fmt: skip
    cheap = [sortie("greedy", i, [10.0] * (8 + i), [0.05] + [0.045 - 0.001 * i] * (8 + i),
                    step=0.1 + 0.001 * i) for i in range(2)]  # fmt: skip
    assert deep[0].at_fuel(85.0) == (pytest.approx(0.2), 0.02)  # two cards done by 85 lb
    assert deep[0].at_fuel(80.0)[1] == 0.02 and deep[0].at_fuel(79.9)[1] == 0.03
    s = summarize(deep + cheap)
    mcts, greedy = s["policies"]["mcts"], s["policies"]["greedy"]
    assert mcts["common_fuel_lb"] == greedy["common_fuel_lb"] == 80.0  # greedy-0 burned 80
    # mcts: RMSE 0.02 / 0.019 after 80 lb; greedy: 0.045 after all its cards
    assert mcts["rmse_reduction_per_lb_at_common_mean"] == pytest.approx(
        np.mean([(0.05 - 0.02) / 80, (0.05 - 0.019) / 80])  # RMSE(F): index 2 of each
    )
    assert greedy["rmse_reduction_per_lb_at_common_mean"] == pytest.approx(0.0055 / 80)
    assert greedy["rmse_reduction_per_lb_mean"] == pytest.approx(np.mean([0.005 / 80, 0.006 / 90]))
    assert mcts["dU_per_fuel_at_common_mean"] == pytest.approx(np.mean([0.2, 0.204]) / 80)
    assert greedy["dU_per_fuel_at_common_mean"] == pytest.approx(np.mean([0.8, 0.808]) / 80)
    w = {(x["a"], x["b"], x["metric"]): x["p"] for x in s["welch"]}
    assert w[("mcts", "greedy", "rmse_reduction_per_lb_at_common")] < 0.01
