"""Summary statistics of sortie folders: finding and loading their metrics, grouping them by
policy (or setting/policy), mean ± sd per group, the cumulative-dU and against-fuel curves, and
the one-sided Welch tests between groups (the `report --json` structure).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ftplan.core.errors import SortieError
from ftplan.evaluation.metrics import SortieMetrics, mean_sd, welch_greater
from ftplan.sortie.discover import find_sorties
from ftplan.sortie.folder import Sortie

METRICS = (
    "dU_tot",
    "dU_per_fuel",
    "fuel_lb",
    "true_rmse",
    "rmse_reduction_per_lb",
    "coverage_end",
    "dU_per_fuel_at_common",
    "rmse_reduction_per_lb_at_common",
)
LOWER_IS_BETTER = ("fuel_lb", "true_rmse")
POLICY_ORDER = ("mcts", "lookahead", "greedy", "fixed")
POLICY_NAMES = {
    "mcts": "MCTS-wIVR",
    "lookahead": "Lookahead-wIVR",
    "greedy": "Greedy-wIVR",
    "fixed": "Fixed card",
}


def load_metrics(
    paths: Iterable[str | Path], skipped: list[str] | None = None
) -> list[SortieMetrics]:
    """Metrics of every sortie. A sortie found inside a folder of sorties that has no metrics
    yet (not fitted, or broken) is left out and named in `skipped`; one named directly fails."""
    out = []
    for p, direct in find_sorties(paths):
        try:
            out.append(SortieMetrics.from_sortie(Sortie.load(p)))
        except SortieError as e:
            if direct:
                raise
            if skipped is not None:
                skipped.append(f"{p.name}: {e}")
    if not out:
        raise SortieError("no sortie with metrics to report (run fit-baseline first)")
    return out


def _at_common(m: SortieMetrics, metric: str, at_lb: float | None) -> float | None:
    """The per-lb metrics at the setting's common fuel F: dU(F) / F and
    (RMSE after the baseline - RMSE(F)) / F, where X(F) is after the last card done by F."""
    if at_lb is None or at_lb <= 0 or m.k == 0:
        return None
    du, rmse = m.at_fuel(at_lb)
    if metric == "dU_per_fuel_at_common":
        return du / at_lb
    if rmse is None:  # no truth (then true_rmse[0] is None too)
        return None
    return (m.true_rmse[0] - rmse) / at_lb


def _metric_value(m: SortieMetrics, metric: str, at_lb: float | None = None) -> float | None:
    if metric.endswith("_at_common"):
        return _at_common(m, metric, at_lb)
    return {
        "dU_tot": m.du_tot,
        "dU_per_fuel": m.du_per_fuel,
        "fuel_lb": m.fuel_lb,
        "true_rmse": m.final_true_rmse,
        "true_rmse_all": m.final_true_rmse_all,
        "rmse_reduction_per_lb": m.rmse_reduction_per_lb,
        "cards": float(m.k),
        "distinct_cards": float(m.distinct_cards),
        "coverage_base": m.coverage(0),
        "coverage_end": m.coverage(-1),
        "true_rmse_ratio": m.rmse_ratio,
        "nlpd_end": (m.calibration[-1] or {}).get("nlpd") if m.calibration else None,
    }[metric]


def _setting(m: SortieMetrics) -> str:
    """What a sortie was flown under besides its policy: profile, fuel budget if any, and the
    truth (the stand-in's aerodynamics) unless nominal, e.g. 'ftplan 1500 lb on cmq-minus30'."""
    budget = "" if m.fuel_budget_lb is None else f" {m.fuel_budget_lb:g} lb"
    truth = "" if m.truth == "nominal" else f" on {m.truth}"
    return (m.profile or "paper") + budget + truth


def group_name(group: str) -> str:
    """Display name: 'MCTS-wIVR', or 'MCTS-wIVR [ftplan 1500 lb]' for a setting/policy group."""
    setting, _, policy = group.rpartition("/")
    name = POLICY_NAMES.get(policy, policy)
    return f"{name} [{setting}]" if setting else name


def _groups(metrics: Sequence[SortieMetrics]) -> dict[str, list[SortieMetrics]]:
    """Sorties by policy, or by setting/policy (setting = profile and fuel budget) when the
    sorties were flown under more than one setting."""
    several = len({_setting(m) for m in metrics}) > 1
    order = {p: i for i, p in enumerate(POLICY_ORDER)}
    keys = sorted(
        {(_setting(m), m.policy) for m in metrics},
        key=lambda k: (k[0], order.get(k[1], len(order)), k[1]),
    )
    out: dict[str, list[SortieMetrics]] = {}
    for setting, pol in keys:
        g = f"{setting}/{pol}" if several else pol
        out[g] = [m for m in metrics if m.policy == pol and _setting(m) == setting]
    return out


def common_fuel(groups: dict[str, list[SortieMetrics]]) -> dict[str, float | None]:
    """Group (of _groups) -> the least planner fuel any sortie of its setting (profile and
    budget) burned: the fuel every policy of the setting had spent, so their gains can be set
    side by side (a sortie that stopped early, e.g. at the card cap, is not credited with a
    small denominator)."""
    least: dict[str, float] = {}
    for ms in groups.values():
        for m in ms:
            if m.k > 0:
                s = _setting(m)
                least[s] = min(least.get(s, math.inf), m.fuel_lb)
    return {g: least.get(_setting(ms[0])) for g, ms in groups.items()}


def group_of(metrics: Sequence[SortieMetrics]) -> dict[str, str]:
    """Sortie name -> the group its row is in (policy, or setting/policy)."""
    return {m.name: g for g, ms in _groups(metrics).items() for m in ms}


def _clean(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def cumulative_bands(ms: Sequence[SortieMetrics]) -> tuple[list[float], list[float]]:
    """Mean and sd (ddof=1) of cumulative dU at each maneuver index across sorties."""
    k = max((m.k for m in ms), default=0)
    mat = np.full((len(ms), k), np.nan)
    for i, m in enumerate(ms):
        mat[i, : m.k] = m.cum_du
    means, sds = [], []
    for j in range(k):
        mu, sd = mean_sd(list(mat[:, j]))
        means.append(mu)
        sds.append(0.0 if not math.isfinite(sd) else sd)
    return means, sds


FUEL_STEP_LB = 25.0  # resolution of the against-fuel curves


def fuel_curves(ms: Sequence[SortieMetrics]) -> dict[str, list[float | None]]:
    """True RMSE and U/U_0 against fuel burned on planner cards: each sortie's values after
    each card, held (step-wise) until the next card's fuel is burned, on a common fuel axis up
    to the smallest total any of the group's sorties burned (so every point averages all n);
    mean and sd (ddof=1) across sorties."""
    done = [m for m in ms if m.k > 0]
    out: dict[str, list[float | None]] = {"fuel_axis": []}
    for key in ("rmse_vs_fuel", "U_vs_fuel"):
        out[f"{key}_mean"], out[f"{key}_sd"] = [], []
    if not done:
        return out
    axis = np.arange(0.0, min(m.fuel_lb for m in done) + 1e-9, FUEL_STEP_LB)
    rmse, unc = [], []
    for m in done:
        at = m.cards_done_by(axis)
        unc.append(np.concatenate([[1.0], np.asarray(m.u) / m.u0])[at])
        if m.has_truth:
            rmse.append(np.asarray(m.true_rmse, float)[at])
    out["fuel_axis"] = [float(v) for v in axis]
    for key, rows in (("rmse_vs_fuel", rmse), ("U_vs_fuel", unc)):
        if not rows:
            continue
        mat = np.array(rows)
        stats_ = [mean_sd(list(mat[:, j])) for j in range(axis.size)]
        out[f"{key}_mean"] = [_clean(mu) for mu, _ in stats_]
        out[f"{key}_sd"] = [_clean(sd) if math.isfinite(sd) else 0.0 for _, sd in stats_]
    return out


def summarize(metrics: Sequence[SortieMetrics]) -> dict[str, Any]:
    """The --json structure of issue 4 section 4 (plus curves, sd of true RMSE, t and df)."""
    policies: dict[str, Any] = {}
    by_policy = _groups(metrics)
    common = common_fuel(by_policy)
    for p, ms in by_policy.items():
        row: dict[str, Any] = {"n": len(ms), "name": group_name(p), "common_fuel_lb": common[p]}
        for metric, key in (
            ("dU_tot", "dU_tot"),
            ("dU_per_fuel", "dU_per_fuel"),
            ("fuel_lb", "fuel"),
            ("true_rmse", "true_rmse"),
            ("true_rmse_all", "true_rmse_all"),
            ("rmse_reduction_per_lb", "rmse_reduction_per_lb"),
            ("cards", "cards"),
            ("distinct_cards", "distinct_cards"),
            ("coverage_base", "coverage_base"),
            ("coverage_end", "coverage_end"),
            ("true_rmse_ratio", "true_rmse_ratio"),
            ("nlpd_end", "nlpd_end"),
            ("dU_per_fuel_at_common", "dU_per_fuel_at_common"),
            ("rmse_reduction_per_lb_at_common", "rmse_reduction_per_lb_at_common"),
        ):
            mu, sd = mean_sd([_metric_value(m, metric, common[p]) for m in ms])
            row[f"{key}_mean"], row[f"{key}_sd"] = _clean(mu), _clean(sd)
        pmu, psd = mean_sd([m.predicted_fuel_lb for m in ms])
        row["predicted_fuel_mean"], row["predicted_fuel_sd"] = _clean(pmu), _clean(psd)
        means, sds = cumulative_bands(ms)
        row["cum_dU_mean"] = [_clean(v) for v in means]
        row["cum_dU_sd"] = [_clean(v) for v in sds]
        row.update(fuel_curves(ms))
        policies[p] = row
    welch = []
    for a, b in itertools.permutations(by_policy, 2):
        (pa, _, qa), (pb, _, qb) = a.rpartition("/"), b.rpartition("/")
        if pa != pb and qa != qb:  # across settings only the same policy is compared
            continue
        for metric in METRICS:
            res = welch_greater(
                [_metric_value(m, metric, common[a]) for m in by_policy[a]],
                [_metric_value(m, metric, common[b]) for m in by_policy[b]],
            )
            welch.append(
                {
                    "a": a,
                    "b": b,
                    "metric": metric,
                    "p": _clean(res.p),
                    "t": _clean(res.t),
                    "df": _clean(res.df),
                }
            )
    return {
        "policies": policies,
        "welch": welch,
        "sorties": [m.to_dict() for m in metrics],
    }
