"""Fuel flow: the paper's ln(mdot) in M and h (App. A-2) and ftplan's power form, which adds the
flight path's Ps/V and the induced-drag load n C_L behind an engine lag.

Units: ft, lb, lb/s (see ftplan.atmosphere).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ftplan.aero.errors import AeroFitError
from ftplan.core.atmosphere import G0_FPS2

MIN_ALTITUDE_SPAN_FT = 2000.0  # below this altitude spread the fuel fit holds b3 = 0


@dataclass
class FuelModel:
    """ln(mdot) = b1 + b2 M + b3 h/10000, mdot in lb/s, h in ft (App. A-2).

    The "power" form (ftplan) adds b4 Ps/V + b5 n C_L: Ps/V = hdot/V + Vdot/g is the thrust
    minus drag per weight the flight path asks for (climbing at constant Mach is what costs:
    the stand-in's 4 g pull-up climbs 8,000 ft in afterburner), n C_L = n^2 W/(qbar S) the
    induced-drag load. Flow is exponential in both, which fits the afterburner's jump (flow
    2 lb/s at military power, 7-10 in afterburner). The demand is lagged by `lag_s` (engine
    spool) before the exponential, in the fit and in prediction alike.
    """

    beta: tuple[float, ...] = (0.0, 0.0, 0.0)
    lag_s: float = 0.0
    # the engine's maximum flow (full afterburner): the exponential is capped there, else a fit
    # on sub-military baseline data extrapolates a 4 g pull-up to thousands of lb
    max_flow_pps: float | None = None
    # the "drag" form (ftplan, issue 22): beta = (b1, b2, b3, b4) on M, h/1e4 and the thrust
    # required per weight T/W - D0/W = Ps/V + K n C_L (drag polar C_D = C_D0 + K C_L^2, so the
    # induced drag per weight is K n C_L); K = 1 / (pi e AR) from the planform, not fitted:
    # the g dependence is the drag polar's, and the one fitted load coefficient b4 is the
    # engine's sensitivity to thrust, determined by the baseline's climbs as well as its 2 g
    induced_k: float | None = None

    @property
    def power(self) -> bool:
        return len(self.beta) == 5 or self.drag

    @property
    def drag(self) -> bool:
        return self.induced_k is not None

    def flow_pps(
        self,
        mach: np.ndarray | float,
        alt_ft: np.ndarray | float,
        ps_over_v: np.ndarray | float = 0.0,
        n_cl: np.ndarray | float | None = None,
    ) -> np.ndarray:
        """Fuel flow. The power terms default to steady level flight (Ps = 0) at the C_L the
        caller gives as n_cl (0 if omitted, i.e. the paper form's level-flight intercept)."""
        b = self.beta
        lin = b[0] + b[1] * np.asarray(mach, float) + b[2] * np.asarray(alt_ft, float) / 1e4
        load = 0.0 if n_cl is None else np.asarray(n_cl, float)
        if self.drag:
            lin = lin + b[3] * (np.asarray(ps_over_v, float) + self.induced_k * load)
        elif self.power:
            lin = lin + b[3] * np.asarray(ps_over_v, float) + b[4] * load
        return self._cap(np.exp(lin))

    def fit(
        self,
        flow_pps: np.ndarray,
        mach: np.ndarray,
        alt_ft: np.ndarray,
        min_alt_span_ft: float = MIN_ALTITUDE_SPAN_FT,
    ) -> FuelModel:
        """Least squares on the log, tolerant of rank deficiency; returns self.

        The features are centred before numpy's minimum-norm lstsq, so a direction the data do
        not determine gets a zero coefficient rather than an arbitrary split of the intercept;
        the intercept is then exact at the data's mean, so predictions at the flown conditions
        are right. The altitude column counts as undetermined unless the data span at least
        `min_alt_span_ft`: the baseline porpoises all start at 15,000 ft (facts.md section 1),
        and their few hundred feet of climb and sink would otherwise give an altitude slope
        fitted to throttle changes within the maneuver (e.g. 16.7 per 10,000 ft from +-500 ft
        of excursion on the stand-in), absurd anywhere but at 15,000 ft. Non-positive flows
        (stale readings) are dropped.
        """
        f, m, h = (np.asarray(v, float).ravel() for v in (flow_pps, mach, alt_ft))
        ok = np.isfinite(f) & np.isfinite(m) & np.isfinite(h) & (f > 0.0)
        f, m, h = f[ok], m[ok], h[ok]
        if f.size < 2:
            raise AeroFitError("fuel-flow fit needs at least 2 samples with positive fuel flow")
        y = np.log(f)
        feats = np.column_stack([m, h / 1e4])
        mu = feats.mean(axis=0)
        centred = feats - mu
        # Scale columns to unit range so the rank decision is unit-free; an undetermined column
        # is scaled to zero, which lstsq's minimum-norm solution maps to a zero coefficient.
        span = np.ptp(centred, axis=0)
        determined = np.array([span[0] > 1e-9, np.ptp(h) >= max(min_alt_span_ft, 1e-9)])
        scale = np.where(determined, np.where(span > 0, span, 1.0), np.inf)
        coef, *_ = np.linalg.lstsq(centred / scale, y - y.mean(), rcond=1e-8)
        b23 = coef / scale
        b1 = float(y.mean() - b23 @ mu)
        self.beta = (b1, float(b23[0]), float(b23[1]))
        return self

    def fit_power(
        self, flight: list[FlightFeatures], min_alt_span_ft: float = MIN_ALTITUDE_SPAN_FT
    ) -> FuelModel:
        """Fit the power form on recorded maneuvers (features lagged per maneuver); returns self.

        Same rank rules as fit(): centred, unit-range columns, the altitude column held at zero
        unless the data span `min_alt_span_ft`."""
        rows, ys = [], []
        for f in flight:
            x = self._power_columns(f)
            x = engine_lag(x, f.time_s, self.lag_s)
            ok = np.all(np.isfinite(x), axis=1) & np.isfinite(f.flow_pps) & (f.flow_pps > 0)
            rows.append(x[ok])
            ys.append(np.log(f.flow_pps[ok]))
        x, y = np.vstack(rows), np.concatenate(ys)
        if y.size < 5:
            raise AeroFitError("fuel-flow fit needs at least 5 samples with positive fuel flow")
        mu = x.mean(axis=0)
        centred = x - mu
        span = np.ptp(centred, axis=0)
        determined = span > 1e-9
        determined[1] = np.ptp(x[:, 1]) * 1e4 >= max(min_alt_span_ft, 1e-9)
        scale = np.where(determined, np.where(span > 0, span, 1.0), np.inf)
        coef, *_ = np.linalg.lstsq(centred / scale, y - y.mean(), rcond=1e-8)
        b = coef / scale
        self.beta = (float(y.mean() - b @ mu), *(float(v) for v in b))
        return self

    def maneuver_flow(self, f: FlightFeatures) -> np.ndarray:
        """Predicted flow (lb/s) along a (synthesized or flown) trajectory, lag applied."""
        if not self.power:
            return self.flow_pps(f.mach, f.alt_ft)
        x = self._power_columns(f)
        x = engine_lag(x, f.time_s, self.lag_s)
        b = np.asarray(self.beta)
        return self._cap(np.exp(b[0] + x @ b[1:]))

    def _power_columns(self, f: FlightFeatures) -> np.ndarray:
        """The power form's regressors (M, h/1e4, Ps/V, n C_L); the drag form's (M, h/1e4,
        Ps/V + K n C_L), the thrust required per weight less the zero-lift drag."""
        if self.drag:
            return np.column_stack([f.mach, f.alt_ft / 1e4, f.ps_over_v + self.induced_k * f.n_cl])
        return np.column_stack([f.mach, f.alt_ft / 1e4, f.ps_over_v, f.n_cl])

    def _cap(self, flow: np.ndarray) -> np.ndarray:
        return flow if self.max_flow_pps is None else np.minimum(flow, self.max_flow_pps)


def engine_lag(x: np.ndarray, t: np.ndarray, lag_s: float) -> np.ndarray:
    """First-order lag of each column of x (rows at times t), starting settled at row 0."""
    if lag_s <= 0 or x.shape[0] < 2:
        return x
    out = np.empty_like(x)
    out[0] = x[0]
    gain = 1.0 - np.exp(-np.diff(t) / lag_s)
    for i in range(1, x.shape[0]):
        out[i] = out[i - 1] + gain[i - 1] * (x[i] - out[i - 1])
    return out


@dataclass(frozen=True)
class FlightFeatures:
    """What the cost models read along a trajectory (arrays, one row per sample)."""

    time_s: np.ndarray
    mach: np.ndarray
    alt_ft: np.ndarray
    ps_over_v: np.ndarray  # hdot/V + Vdot/g
    n_cl: np.ndarray  # n^2 W/(qbar S)
    flow_pps: np.ndarray  # recorded flow (NaN for a synthesized trajectory)

    @classmethod
    def from_columns(
        cls, c: dict[str, np.ndarray], zero_fuel_lb: float, s_ft2: float
    ) -> FlightFeatures:
        t = np.asarray(c["time_s"], float)
        h = np.asarray(c["alt_ft"], float)
        v = np.asarray(c["vtrue_fps"], float)
        nz = np.asarray(c["nz_g"], float)
        w = zero_fuel_lb + np.asarray(c["fuel_lb"], float)
        if t.size >= 3 and np.all(np.diff(t) > 0):
            ps = np.gradient(h, t) / v + np.gradient(v, t) / G0_FPS2
        else:
            ps = np.zeros_like(t)
        return cls(
            time_s=t,
            mach=np.asarray(c["mach"], float),
            alt_ft=h,
            ps_over_v=ps,
            n_cl=nz * nz * w / (np.asarray(c["qbar_psf"], float) * s_ft2),
            flow_pps=np.asarray(c["fuel_flow_pps"], float),
        )
