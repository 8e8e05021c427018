"""Sortie metrics (facts.md section 1) and the one-sided Welch test the paper uses.

U_k        = sum_i w_i sigma_k^2(e_i) over the evaluation grid (weights sum to 1),
             hyperparameters frozen at fit-baseline (paper profile; refitted per update
             under gp.refit: every_update, so dU_k can then be negative)
U_0        = U after the three baseline maneuvers
dU_k       = (U_{k-1} - U_k) / U_0
dU_tot     = sum_k dU_k over the planner maneuvers
fuel       = fuel burned over the planner maneuvers including the transitions between them:
             fuel column at the last row of the last baseline recording minus the fuel column
             at the last row of the final maneuver's recording (= the sum of the per-maneuver
             "fuel since the previous recording ended")
dU/fuel    = dU_tot / fuel_lb  (Table III: 0.342 / 753 = 4.54e-4)
true RMSE  = sqrt(sum_i w_i (mu_k(e_i) - Cm_true(e_i))^2), stand-in sorties only
calibration: 2-sigma coverage, mean |z|, NLPD, RMSE per Mach slice (ftplan/calibration.py)
RMSE reduction per lb = (true RMSE after the baseline - at the end) / fuel_lb
cards      = planner maneuvers flown; distinct = how many different ones
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import stats

from ftplan.core.errors import SortieError

if TYPE_CHECKING:
    from ftplan.sortie.debrief import Debrief
    from ftplan.sortie.folder import Sortie


def weighted_rmse(mean: np.ndarray, truth: np.ndarray, weights: np.ndarray) -> float:
    """sqrt(sum_i w_i (mu_i - c_i)^2); with uniform weights the plain RMSE over the grid."""
    err = np.asarray(mean, dtype=float) - np.asarray(truth, dtype=float)
    return float(np.sqrt(np.asarray(weights, dtype=float) @ (err * err)))


def du_step(u_prev: float, u: float, u0: float) -> float:
    """dU_k = (U_{k-1} - U_k) / U_0 (facts.md section 1): the one home of this formula."""
    return (u_prev - u) / u0


def grid_rmse(mean: np.ndarray, truth: np.ndarray) -> float:
    """True RMSE over every grid point alike, whatever evaluation_grid.weights says."""
    truth = np.asarray(truth, dtype=float)
    return weighted_rmse(mean, truth, np.full(truth.shape, 1.0 / truth.size))


def delta_u(u0: float, u: Sequence[float]) -> list[float]:
    """dU_k for k = 1..K, where u = [U_1, ..., U_K] and U_0 precedes U_1."""
    if not u0 > 0:
        raise ValueError(f"U_0 must be positive, got {u0}")
    prev = [u0, *u[:-1]]
    return [du_step(a, b, u0) for a, b in zip(prev, u, strict=True)]


def per_fuel(du_tot: float, fuel_lb: float) -> float:
    """dU/fuel = dU_tot / fuel_lb; NaN when no fuel was burned (nothing to normalise by)."""
    return du_tot / fuel_lb if fuel_lb > 0 else math.nan


@dataclass(frozen=True)
class SortieMetrics:
    """The metrics of one sortie, from its debriefs (planner maneuvers k = 1..K)."""

    name: str
    policy: str
    source: str
    u0: float
    u: tuple[float, ...]  # U_k after each planner maneuver
    fuel: tuple[float, ...]  # lb per planner maneuver incl. the transition before it
    labels: tuple[str, ...]  # card label per planner maneuver
    tracking_rms_g: tuple[float, ...]  # Nz RMS tracking error per planner maneuver
    true_rmse: tuple[float | None, ...]  # after baseline (index 0) and each planner maneuver
    baseline: tuple[Debrief, ...] = field(default=(), compare=False)  # baseline debriefs
    # the planner's own fuel estimate per card (base + transition), to set against `fuel`
    predicted_fuel: tuple[float | None, ...] = ()
    profile: str = "paper"
    # calibration.GridCalibration as dicts: after baseline (index 0) and each planner maneuver
    calibration: tuple[dict[str, Any] | None, ...] = field(default=(), compare=False)
    heldout: tuple[dict[str, Any] | None, ...] = field(default=(), compare=False)  # per planned

    def coverage(self, at: int) -> float | None:
        """2-sigma grid coverage after baseline (at=0) or at the end (at=-1); None without truth."""
        c = self.calibration[at] if self.calibration else None
        return None if c is None else c.get("coverage_2sigma")

    @property
    def rmse_ratio(self) -> float | None:
        """End-of-sortie true RMSE over the baseline's."""
        r0, r1 = (self.true_rmse[0], self.true_rmse[-1]) if self.true_rmse else (None, None)
        return None if r0 is None or r1 is None or r0 <= 0 else r1 / r0

    fuel_budget_lb: float | None = None  # a fuel-budgeted sortie's budget
    # true RMSE over the whole grid alike (= true_rmse when the weights are uniform)
    true_rmse_all: tuple[float | None, ...] = ()
    planned: tuple[Debrief, ...] = field(default=(), compare=False)  # planned debriefs
    truth: str = "nominal"  # the stand-in's aerodynamics it was flown on (configs/truths/)

    @property
    def k(self) -> int:
        return len(self.u)

    @property
    def du(self) -> list[float]:
        return delta_u(self.u0, list(self.u)) if self.u else []

    @property
    def cum_du(self) -> list[float]:
        return list(np.cumsum(self.du)) if self.u else []

    @property
    def du_tot(self) -> float:
        return float(sum(self.du))

    @property
    def fuel_lb(self) -> float:
        return float(sum(self.fuel))

    @property
    def predicted_fuel_lb(self) -> float | None:
        ok = [v for v in self.predicted_fuel if v is not None]
        return float(sum(ok)) if ok and len(ok) == len(self.predicted_fuel) else None

    @property
    def du_per_fuel(self) -> float:
        return per_fuel(self.du_tot, self.fuel_lb)

    @property
    def final_true_rmse(self) -> float | None:
        return self.true_rmse[-1] if self.true_rmse else None

    @property
    def rmse_reduction_per_lb(self) -> float | None:
        """(true RMSE after the baseline - at the end) / fuel burned on planner cards."""
        if not self.has_truth or self.k == 0:
            return None
        return _finite_or_none(per_fuel(self.true_rmse[0] - self.true_rmse[-1], self.fuel_lb))

    def cards_done_by(self, fuel_lb: np.ndarray | float) -> np.ndarray:
        """How many planner cards were finished within fuel_lb of planner fuel (elementwise):
        the index into true_rmse / [U0, *u] of the state the sortie was in by then."""
        burned = np.concatenate([[0.0], np.cumsum(self.fuel)])
        return np.searchsorted(burned, np.asarray(fuel_lb, float) + 1e-9, side="right") - 1

    def at_fuel(self, fuel_lb: float) -> tuple[float, float | None]:
        """(dU, true RMSE) after the last planner card finished within fuel_lb of planner
        fuel: what the sortie had bought with that much (equal-fuel comparisons)."""
        at = int(self.cards_done_by(fuel_lb))
        rmse = self.true_rmse[at] if self.has_truth else None
        return float(sum(self.du[:at])), rmse

    @property
    def final_true_rmse_all(self) -> float | None:
        return self.true_rmse_all[-1] if self.true_rmse_all else None

    @property
    def distinct_cards(self) -> int:
        return len(set(self.labels))

    @property
    def has_truth(self) -> bool:
        return bool(self.true_rmse) and all(v is not None for v in self.true_rmse)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "policy": self.policy,
            "profile": self.profile,
            "truth": self.truth,
            "source": self.source,
            "k": self.k,
            "U0": self.u0,
            "U": list(self.u),
            "dU": self.du,
            "cum_dU": self.cum_du,
            "dU_tot": self.du_tot,
            "fuel": list(self.fuel),
            "fuel_lb": self.fuel_lb,
            "predicted_fuel": list(self.predicted_fuel),
            "predicted_fuel_lb": self.predicted_fuel_lb,
            "dU_per_fuel": _finite_or_none(self.du_per_fuel),
            "true_rmse": list(self.true_rmse),
            "final_true_rmse": self.final_true_rmse,
            "rmse_reduction_per_lb": self.rmse_reduction_per_lb,
            "true_rmse_all": list(self.true_rmse_all),
            "distinct_cards": self.distinct_cards,
            "fuel_budget_lb": self.fuel_budget_lb,
            "tracking_rms_g": list(self.tracking_rms_g),
            "cards": list(self.labels),
            "calibration": list(self.calibration),
            "heldout": list(self.heldout),
            "true_rmse_ratio": self.rmse_ratio,
        }

    @classmethod
    def from_sortie(cls, sortie: Sortie) -> SortieMetrics:
        """From the fit record and the debriefs; a sortie not yet fitted has no metrics."""
        if not sortie.has_model:
            raise SortieError(
                f"{sortie.path}: no metrics before fit-baseline (run `{sortie.next_command()}`)"
            )
        u0 = sortie.model.u0()
        fit = sortie.model.fit_record()
        rmse0 = fit.get("true_rmse")
        # sorties from before true_rmse_all: their weights were uniform, so it is true_rmse
        rmse_all = [fit.get("true_rmse_all", rmse0)]
        baseline, planned = [], []
        for slot in sortie.slots():
            if not slot.updated:
                continue
            d = sortie.read_debrief(slot)
            (baseline if slot.kind == "baseline" else planned).append((slot, d))
        u, fuel, labels, track, rmse, pred = [], [], [], [], [rmse0], []
        cal, held = [_mapping_or_none(sortie.model.fit_record().get("calibration"))], []
        for slot, d in planned:
            card = sortie.read_card(slot) if slot.card_path.exists() else None
            pred.append(None if card is None else card.expected_fuel_lb)
            u.append(_number(d.U, "U", slot.debrief_path))
            fuel.append(
                _number(d.fuel_since_previous_lb, "fuel_since_previous_lb", slot.debrief_path)
            )
            labels.append(d.maneuver.label())
            track.append(math.nan if d.nz_rms_error_g is None else d.nz_rms_error_g)
            rmse.append(d.true_rmse)
            cal.append(_asdict_or_none(d.calibration))
            held.append(_asdict_or_none(d.heldout))
            rmse_all.append(d.true_rmse if d.true_rmse_all is None else d.true_rmse_all)
        return cls(
            name=sortie.name,
            policy=sortie.policy,
            source=sortie.source,
            u0=u0,
            u=tuple(u),
            fuel=tuple(fuel),
            labels=tuple(labels),
            tracking_rms_g=tuple(track),
            true_rmse=tuple(None if v is None else float(v) for v in rmse),
            baseline=tuple(d for _, d in baseline),
            predicted_fuel=tuple(None if v is None else float(v) for v in pred),
            profile=sortie.profile,
            calibration=tuple(cal),
            heldout=tuple(held),
            fuel_budget_lb=sortie.settings.fuel_budget.budget_lb,
            true_rmse_all=tuple(None if v is None else float(v) for v in rmse_all),
            planned=tuple(d for _, d in planned),
            truth=sortie.truth_name,
        )


def _number(v: float | None, key: str, path: Any) -> float:
    if v is None:
        raise SortieError(f"{path}: {key}: expected a number, got None")
    return float(v)


def _mapping_or_none(v: Any) -> dict[str, Any] | None:
    return dict(v) if isinstance(v, dict) else None


def _asdict_or_none(v: Any) -> dict[str, Any] | None:
    """A debrief's calibration / held-out dataclass as a plain dict (report JSON)."""
    return None if v is None else dataclasses.asdict(v)


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


# --------------------------------------------------------------------------- statistics


def mean_sd(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof = 1, as in the paper's Table III)."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    sd = float(np.std(x, ddof=1)) if x.size > 1 else math.nan
    return float(np.mean(x)), sd


@dataclass(frozen=True)
class WelchResult:
    t: float
    df: float
    p: float


def welch_greater(a: Sequence[float], b: Sequence[float]) -> WelchResult:
    """One-sided Welch t-test of H1: mean(a) > mean(b) (scipy, equal_var=False)."""
    xa = np.asarray([v for v in a if v is not None and math.isfinite(v)], dtype=float)
    xb = np.asarray([v for v in b if v is not None and math.isfinite(v)], dtype=float)
    if xa.size < 2 or xb.size < 2:
        return WelchResult(math.nan, math.nan, math.nan)
    va, vb = xa.var(ddof=1) / xa.size, xb.var(ddof=1) / xb.size
    if va + vb == 0.0:  # identical constant samples: the test is undefined
        return WelchResult(math.nan, math.nan, math.nan)
    res = stats.ttest_ind(xa, xb, equal_var=False, alternative="greater")
    df = (va + vb) ** 2 / (va**2 / (xa.size - 1) + vb**2 / (xb.size - 1))
    return WelchResult(float(res.statistic), float(df), float(res.pvalue))


def welch_from_stats(
    mean_a: float, sd_a: float, n_a: int, mean_b: float, sd_b: float, n_b: int
) -> WelchResult:
    """The same test from summary statistics (how the paper computed its p-values)."""
    va, vb = sd_a**2 / n_a, sd_b**2 / n_b
    t = (mean_a - mean_b) / math.sqrt(va + vb)
    # Welch-Satterthwaite degrees of freedom
    df = (va + vb) ** 2 / (va**2 / (n_a - 1) + vb**2 / (n_b - 1))
    return WelchResult(t, df, float(stats.t.sf(t, df)))
