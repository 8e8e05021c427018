"""A maneuver's debrief: how the card was flown (tracking, Mach hold, fuel, data quality) and what
it did to the belief (U_k, dU_k, true RMSE). Written to maneuvers/NN_<kind>/debrief.yaml.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ftplan.belief.calibration import GridCalibration, HeldOutCheck
from ftplan.core.errors import ConfigError, SortieError
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, duration_s
from ftplan.settings import Flight, build
from ftplan.telemetry.recorder import find_gaps

# The recording starts when the director presses start, the pilot starts the pull a moment
# later: the commanded profile is compared at the start offset (within this window) that fits
# the flown Nz best, and that offset is reported as align_lag_s. A long recording (X-Plane: the
# director may start recording well before the pull) widens the window to the whole recording.
_LAG_WINDOW_S = (-1.0, 5.0)
_LAG_STEP_S = 0.05
_LAG_MAX_S = 600.0  # the pull starts within 10 minutes of pressing record


@dataclass(frozen=True)
class Tracking:
    lag_s: float  # commanded profile start relative to the first recorded frame
    rms_g: float
    max_g: float


def tracking_error(m: Maneuver, flight: Flight, t: np.ndarray, nz: np.ndarray) -> Tracking:
    """RMS and max |Nz - G_cmd(t - lag)| at the lag that minimises the RMS."""
    t = np.asarray(t, dtype=float) - float(t[0])
    nz = np.asarray(nz, dtype=float)
    ok = np.isfinite(nz)
    if ok.sum() < 2:
        return Tracking(math.nan, math.nan, math.nan)
    latest = max(_LAG_WINDOW_S[1], float(t[ok][-1]) - duration_s(m, flight) + 1.0)
    latest = min(latest, _LAG_MAX_S)  # a broken time column must not size an array
    lags = np.arange(_LAG_WINDOW_S[0], latest + 1e-9, _LAG_STEP_S)
    # (L, N) commanded matrix: every candidate lag at once
    cmd = commanded_g(m, flight, t[None, ok] - lags[:, None])
    err = nz[None, ok] - cmd
    rms = np.sqrt(np.mean(err * err, axis=1))
    best = int(np.argmin(rms))
    return Tracking(float(lags[best]), float(rms[best]), float(np.max(np.abs(err[best]))))


def count_gaps(t: np.ndarray, sample_rate_hz: float) -> int:
    """Intervals longer than 1.5 sample periods (the recorder's find_gaps rule)."""
    return len(find_gaps(t, sample_rate_hz))


@dataclass(frozen=True)
class Debrief:
    """debrief.yaml. Belief fields are None where they do not apply (baseline, no truth)."""

    index: int
    kind: str
    label: str
    maneuver: Maneuver
    source: str
    samples: int
    duration_s: float
    card_duration_s: float
    gaps: int
    nz_rms_error_g: float | None
    nz_max_error_g: float | None
    align_lag_s: float | None
    nz_peak_g: float
    nz_min_g: float
    mach_target: float
    mach_mean: float
    mach_max_dev: float
    fuel_start_lb: float
    fuel_end_lb: float
    fuel_burned_lb: float  # within the recording
    fuel_since_previous_lb: float | None  # since the previous recording ended: incl. transition
    cm_method: str | None = None
    n_train: int | None = None
    U: float | None = None
    U0: float | None = None
    dU: float | None = None
    cum_dU: float | None = None
    true_rmse: float | None = None
    calibration: GridCalibration | None = None  # after this update, stand-in only
    heldout: HeldOutCheck | None = None  # the belief before it predicting this maneuver
    refit: bool = False  # hyperparameters refitted after conditioning (gp.refit)
    true_rmse_all: float | None = None  # uniform over the whole grid (issue 9)
    # predicted (the plan: card.expected_fuel_lb, plans/NN/predicted.npz) vs flown; planned only
    fuel_predicted_lb: float | None = None  # same span as fuel_since_previous_lb
    rms_alpha_deg: float | None = None  # synthesized vs flown, over the card
    rms_de_deg: float | None = None
    rms_mach: float | None = None
    rms_nz_g: float | None = None
    dU_predicted: float | None = None  # J_acq of the chosen card / U0
    # the plan predicted the aircraft cannot fly this card as written (fixed card; issue 8)
    predicted_infeasible: str | None = None
    # ftplan/acceptance.py: rows dropped at ingest (missing_<ch>, implausible_<ch>) and the
    # completeness problems `update --accept-partial` accepted (empty for a complete maneuver)
    dropped_rows: dict[str, int] = dataclasses.field(default_factory=dict)
    accepted_partial: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["maneuver"] = self.maneuver.to_dict()
        if d["predicted_infeasible"] is None:
            del d["predicted_infeasible"]  # only with feasibility pruning (ftplan profile)
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], file: Any) -> Debrief:
        try:
            return build(cls, dict(data), file)
        except ConfigError as e:
            raise SortieError(str(e)) from None


def flight_quality(
    index: int,
    kind: str,
    m: Maneuver,
    flight: Flight,
    columns: Mapping[str, np.ndarray],
    source: str,
    previous_fuel_end_lb: float | None,
) -> Debrief:
    """The flying half of a debrief, from the recorded columns (no belief fields yet)."""
    t = np.asarray(columns["time_s"], dtype=float)
    if t.size < 2:
        raise SortieError(
            f"maneuver {index:02d}: only {t.size} telemetry row(s) recorded; "
            "fly it again with `ftplan fly --force`"
        )
    nz = np.asarray(columns["nz_g"], dtype=float)
    mach = np.asarray(columns["mach"], dtype=float)
    fuel = np.asarray(columns["fuel_lb"], dtype=float)
    tr = tracking_error(m, flight, t, nz)
    fuel_ok = fuel[np.isfinite(fuel)]
    if fuel_ok.size == 0:
        raise SortieError(f"maneuver {index:02d}: the fuel column has no values")
    f0, f1 = float(fuel_ok[0]), float(fuel_ok[-1])
    return Debrief(
        index=index,
        kind=kind,
        label=m.label(),
        maneuver=m,
        source=source,
        samples=int(t.size),
        duration_s=float(t[-1] - t[0]),
        card_duration_s=float(duration_s(m, flight)),
        gaps=count_gaps(t, flight.sample_rate_hz),
        nz_rms_error_g=_or_none(tr.rms_g),
        nz_max_error_g=_or_none(tr.max_g),
        align_lag_s=_or_none(tr.lag_s),
        nz_peak_g=float(np.nanmax(nz)),
        nz_min_g=float(np.nanmin(nz)),
        mach_target=m.mach,
        mach_mean=float(np.nanmean(mach)),
        mach_max_dev=float(np.nanmax(np.abs(mach - m.mach))),
        fuel_start_lb=f0,
        fuel_end_lb=f1,
        fuel_burned_lb=f0 - f1,
        fuel_since_previous_lb=None if previous_fuel_end_lb is None else previous_fuel_end_lb - f1,
    )


def trajectory_rms(
    t_pred: np.ndarray,
    states: np.ndarray,
    nz_pred: np.ndarray | None,
    t_flown: np.ndarray,
    columns: Mapping[str, np.ndarray],
) -> dict[str, float | None]:
    """RMS of flown minus predicted alpha, de (deg), Mach and Nz over the predicted card.

    The prediction is interpolated to the flown samples (flown time already shifted by the
    pilot's start offset), compared where both exist."""
    t_pred = np.asarray(t_pred, float)
    t_flown = np.asarray(t_flown, float)
    inside = (t_flown >= t_pred[0]) & (t_flown <= t_pred[-1])
    pairs = {
        "rms_alpha_deg": (states[:, 6], "alpha_rad", math.degrees(1.0)),
        "rms_de_deg": (states[:, 7], "de_rad", math.degrees(1.0)),
        "rms_mach": (states[:, 0], "mach", 1.0),
    }
    if nz_pred is not None and np.all(np.isfinite(nz_pred)):
        pairs["rms_nz_g"] = (nz_pred, "nz_g", 1.0)
    out: dict[str, float | None] = {}
    for key, (pred, col, scale) in pairs.items():
        flown = np.asarray(columns[col], float)
        err = flown - np.interp(t_flown, t_pred, np.asarray(pred, float))
        ok = inside & np.isfinite(err)
        out[key] = float(scale * np.sqrt(np.mean(err[ok] ** 2))) if ok.any() else None
    return out


def _or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None
