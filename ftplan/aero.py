"""Aero models fitted from the baseline maneuvers (paper Appendix A): lift, fuel flow, trim.

- `LiftModel`: blended sub/supersonic lift C_L(alpha, M) (App. A-1) and its exact inverse.
- `FuelModel`: ln(mdot) = b1 + b2 M + b3 h/10000 (App. A-2), rank-deficiency safe.
- `TrimModel`: steady-flight stabilator trim de(qbar) = c0 + c1 / qbar.
- `AeroModels`: the three together, fitted from baseline telemetry, YAML-able via to_dict().

Units: rad, psf, ft, lb, lb/s (see ftplan.atmosphere).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ftplan.errors import FtplanError, NumericalError

if TYPE_CHECKING:
    from ftplan.config import Settings


class AeroFitError(FtplanError):
    """Baseline telemetry is insufficient to fit an aero model."""


def cl_from_load_factor(
    nz: np.ndarray | float,
    weight_lb: np.ndarray | float,
    qbar_psf: np.ndarray | float,
    wing_area_ft2: float,
) -> np.ndarray:
    """Lift coefficient from the force balance, C_L = n_z W / (qbar S) (App. A-1, L = n W)."""
    return (
        np.asarray(nz, float)
        * np.asarray(weight_lb, float)
        / (np.asarray(qbar_psf, float) * wing_area_ft2)
    )


# --------------------------------------------------------------------------- lift


@dataclass
class LiftModel:
    """C_L(alpha, M) = C_L0 + (1 - w) a0 alpha / beta_sub + w b0 alpha / beta_sup (App. A-1).

    w(M) = (1 + tanh((M - M_t) / dM)) / 2 is the paper's blend. The blend alone does not remove
    the Prandtl-Glauert singularity at M = 1 (both terms keep weight 1/2 there), so ftplan uses
    beta = sqrt(|1 - M^2|) floored at its value at M_t - dM (|1 - 0.92^2| = 0.1536): inside the
    transition band the compressibility factor is held constant instead of blowing up. The
    action space includes M = 1.0, so this matters.
    """

    cl0: float = 0.0
    a0: float = 0.0  # subsonic slope parameter (per rad, times beta_sub)
    b0: float = 0.0  # supersonic slope parameter (per rad, times beta_sup)
    mach_transition: float = 1.0
    transition_width: float = 0.08

    def _beta_floor(self) -> float:
        m_edge = self.mach_transition - self.transition_width
        return max(abs(1.0 - m_edge * m_edge), 1e-6)

    def blend(self, mach: np.ndarray | float) -> np.ndarray:
        """w(M): 0 deep subsonic, 1 deep supersonic."""
        m = np.asarray(mach, float)
        return 0.5 * (1.0 + np.tanh((m - self.mach_transition) / self.transition_width))

    def _basis(self, mach: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(1 - w)/beta and w/beta, beta = sqrt(max(|1 - M^2|, floor)): C_L = C_L0 + alpha (a0 s_sub
        + b0 s_sup). |1 - M^2| keeps each term real on the far side of M = 1, where the blend
        weight makes it negligible anyway."""
        m = np.asarray(mach, float)
        beta = np.sqrt(np.maximum(np.abs(1.0 - m * m), self._beta_floor()))
        w = self.blend(m)
        return (1.0 - w) / beta, w / beta

    def slope(self, mach: np.ndarray | float) -> np.ndarray:
        """dC_L/dalpha (per rad) of the blended model at Mach M."""
        s_sub, s_sup = self._basis(mach)
        return self.a0 * s_sub + self.b0 * s_sup

    def cl(self, alpha_rad: np.ndarray | float, mach: np.ndarray | float) -> np.ndarray:
        return self.cl0 + np.asarray(alpha_rad, float) * self.slope(mach)

    def alpha(self, cl: np.ndarray | float, mach: np.ndarray | float) -> np.ndarray:
        """alpha (rad) at which the fitted blended model gives C_L: (C_L - C_L0) / slope(M).

        The paper prints alpha = (C_L - C_L0) / (a0 sqrt(1 - M^2)), which does not invert its own
        model (facts.md section 1): the subsonic inverse is (C_L - C_L0) sqrt(1 - M^2) / a0. Since
        the model is linear in alpha at fixed M, dividing by the blended slope is the exact
        inverse of the model as fitted, in every regime.
        """
        s = self.slope(mach)
        if np.any(s <= 0.0):
            bad = np.atleast_1d(np.asarray(mach, float) * np.ones_like(s))[np.atleast_1d(s) <= 0]
            raise NumericalError(
                f"lift model has a non-positive lift slope at M {float(bad[0]):.2f}: "
                "refit from baseline data that spans that Mach"
            )
        return (np.asarray(cl, float) - self.cl0) / s

    def fit(self, cl: np.ndarray, alpha_rad: np.ndarray, mach: np.ndarray) -> LiftModel:
        """Least squares on [1, alpha s_sub(M), alpha s_sup(M)] (App. A-1); returns self.

        With subsonic-only data (the baseline flies M 0.5-0.9) the supersonic column is small
        (w(0.9) = 0.08) and b0 would only soak up the misfit of Prandtl-Glauert at M 0.9, which
        can make the slope at M 1.0 absurd. So b0 is fitted only when some samples reach
        M >= M_t; otherwise b0 = a0 (a neutral continuation through the transition band).
        """
        cl, a, m = (np.asarray(v, float).ravel() for v in (cl, alpha_rad, mach))
        ok = np.isfinite(cl) & np.isfinite(a) & np.isfinite(m)
        cl, a, m = cl[ok], a[ok], m[ok]
        if cl.size < 3 or np.ptp(a) <= 0.0:
            raise AeroFitError("lift fit needs at least 3 samples with varying angle of attack")
        s_sub, s_sup = self._basis(m)
        if not np.any(m >= self.mach_transition):
            design = np.column_stack([np.ones_like(a), a * (s_sub + s_sup)])
            coef, *_ = np.linalg.lstsq(design, cl, rcond=None)
            self.cl0, self.a0 = float(coef[0]), float(coef[1])
            self.b0 = self.a0
        else:
            design = np.column_stack([np.ones_like(a), a * s_sub, a * s_sup])
            coef, *_ = np.linalg.lstsq(design, cl, rcond=None)
            self.cl0, self.a0, self.b0 = (float(c) for c in coef)
        return self


# --------------------------------------------------------------------------- fuel


MIN_ALTITUDE_SPAN_FT = 2000.0  # below this altitude spread the fuel fit holds b3 = 0


@dataclass
class FuelModel:
    """ln(mdot) = b1 + b2 M + b3 h/10000, mdot in lb/s, h in ft (App. A-2)."""

    beta: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def flow_pps(self, mach: np.ndarray | float, alt_ft: np.ndarray | float) -> np.ndarray:
        b1, b2, b3 = self.beta
        return np.exp(b1 + b2 * np.asarray(mach, float) + b3 * np.asarray(alt_ft, float) / 1e4)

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


# --------------------------------------------------------------------------- trim


@dataclass
class TrimModel:
    """Stabilator trim for steady wings-level flight, de(qbar) = c0 + c1 / qbar (rad).

    Why 1/qbar: in level flight C_L = W / (qbar S), and the trim deflection is close to linear in
    C_L (de = de0 + (d de / d C_L) C_L), so it is linear in 1/qbar. Two parameters also stay well
    determined by the three baseline Mach numbers.
    """

    c0: float = 0.0
    c1: float = 0.0

    def de_rad(self, qbar_psf: np.ndarray | float) -> np.ndarray:
        return self.c0 + self.c1 / np.asarray(qbar_psf, float)

    def fit(self, de_rad: np.ndarray, qbar_psf: np.ndarray) -> TrimModel:
        d, q = (np.asarray(v, float).ravel() for v in (de_rad, qbar_psf))
        ok = np.isfinite(d) & np.isfinite(q) & (q > 0.0)
        d, q = d[ok], q[ok]
        if d.size < 1:
            raise AeroFitError("trim fit needs steady-flight samples")
        x = 1.0 / q
        if np.ptp(x) <= 1e-12 * max(float(np.max(x)), 1e-300):
            # One flight condition only: hold the mean trim, no slope.
            self.c0, self.c1 = float(d.mean()), 0.0
            return self
        design = np.column_stack([np.ones_like(x), x])
        coef, *_ = np.linalg.lstsq(design, d, rcond=None)
        self.c0, self.c1 = float(coef[0]), float(coef[1])
        return self


# --------------------------------------------------------------------------- bundle

STEADY_NZ_TOLERANCE_G = 0.15  # a sample counts as steady flight if |n_z - 1| is below this


@dataclass
class AeroModels:
    """Lift, fuel and trim models fitted from the three baseline maneuvers."""

    lift: LiftModel
    fuel: FuelModel
    trim: TrimModel

    @classmethod
    def fit_from_baseline(
        cls, frames: list[dict[str, np.ndarray]], settings: Settings
    ) -> AeroModels:
        """Fit all three from baseline telemetry, one dict of channel columns per maneuver.

        Needed channels: time_s, mach, qbar_psf, alpha_rad, de_rad, nz_g, alt_ft,
        fuel_flow_pps, fuel_lb. Weight = zero-fuel weight + fuel on board. Trim uses the leading
        and trailing steady segments (first/last `steady_segment_s` of each record) where
        |n_z - 1| < 0.15 g.
        """
        if not frames:
            raise AeroFitError("no baseline telemetry to fit the aero models")
        need = ("time_s", "mach", "qbar_psf", "alpha_rad", "de_rad", "nz_g", "alt_ft")
        need += ("fuel_flow_pps", "fuel_lb")
        cols: dict[str, list[np.ndarray]] = {k: [] for k in need}
        steady: list[np.ndarray] = []
        for i, fr in enumerate(frames):
            missing = [k for k in need if k not in fr]
            if missing:
                raise AeroFitError(
                    f"baseline maneuver {i}: missing channel(s) {', '.join(missing)}"
                )
            arrs = {k: np.asarray(fr[k], float).ravel() for k in need}
            t = arrs["time_s"] - arrs["time_s"][0] if arrs["time_s"].size else arrs["time_s"]
            seg = settings.flight.steady_segment_s
            window = (t <= seg + 1e-9) | (t >= t[-1] - seg - 1e-9) if t.size else t.astype(bool)
            steady.append(window & (np.abs(arrs["nz_g"] - 1.0) < STEADY_NZ_TOLERANCE_G))
            for k in need:
                cols[k].append(arrs[k])
        c = {k: np.concatenate(v) for k, v in cols.items()}
        steady_mask = np.concatenate(steady)
        ac = settings.aircraft
        weight = ac.zero_fuel_weight_lb + c["fuel_lb"]
        cl = cl_from_load_factor(c["nz_g"], weight, c["qbar_psf"], ac.wing_area_ft2)
        ok = c["qbar_psf"] > 1.0
        lift = LiftModel(
            mach_transition=settings.lift_model.mach_transition,
            transition_width=settings.lift_model.transition_width,
        ).fit(cl[ok], c["alpha_rad"][ok], c["mach"][ok])
        fuel = FuelModel().fit(c["fuel_flow_pps"], c["mach"], c["alt_ft"])
        if not np.any(steady_mask):
            steady_mask = np.abs(c["nz_g"] - 1.0) < STEADY_NZ_TOLERANCE_G
        trim = TrimModel().fit(c["de_rad"][steady_mask], c["qbar_psf"][steady_mask])
        return cls(lift=lift, fuel=fuel, trim=trim)

    def to_dict(self) -> dict[str, Any]:
        """Plain numbers, YAML/JSON-able."""
        return {
            "lift": {
                "cl0": self.lift.cl0,
                "a0": self.lift.a0,
                "b0": self.lift.b0,
                "mach_transition": self.lift.mach_transition,
                "transition_width": self.lift.transition_width,
            },
            "fuel": {"beta": list(self.fuel.beta)},
            "trim": {"c0": self.trim.c0, "c1": self.trim.c1},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AeroModels:
        try:
            lift = LiftModel(**{k: float(v) for k, v in d["lift"].items()})
            beta = tuple(float(v) for v in d["fuel"]["beta"])
            if len(beta) != 3:
                raise ValueError("fuel.beta needs 3 numbers")
            trim = TrimModel(c0=float(d["trim"]["c0"]), c1=float(d["trim"]["c1"]))
        except (KeyError, TypeError, ValueError) as e:
            raise FtplanError(f"aero models: malformed record ({e})") from None
        return cls(lift=lift, fuel=FuelModel(beta=beta), trim=trim)  # type: ignore[arg-type]
