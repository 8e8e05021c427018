"""Lift: C_L from the force balance, and the blended sub/supersonic C_L(alpha, M) (App. A-1).

Units: rad, psf, ft, lb (see ftplan.atmosphere).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ftplan.aero.errors import AeroFitError
from ftplan.core.atmosphere import dynamic_pressure_psf
from ftplan.core.errors import NumericalError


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


def level_cl(mach: float, alt_ft: float, weight_lb: float, wing_area_ft2: float) -> float:
    """C_L of steady level flight (n = 1): the n C_L term of the power fuel form at 1 g."""
    return float(weight_lb / (dynamic_pressure_psf(mach, alt_ft) * wing_area_ft2))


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
    # form "mach_linear" (ftplan): C_L = cl0 + c1 M + (a0 + a1 M) alpha; b0 unused. Chosen from
    # the stand-in's data: slope 3.9/rad at M0.5-0.8, 4.1 at M0.9, 4.4 at M1.0 and C_L0 rising
    # 0.085 -> 0.10, where Prandtl-Glauert fitted on M0.5-0.9 says 6.8/rad at M0.9.
    form: str = "paper"
    c1: float = 0.0
    a1: float = 0.0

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
        """dC_L/dalpha (per rad) of the fitted model at Mach M."""
        if self.form == "mach_linear":
            return self.a0 + self.a1 * np.asarray(mach, float)
        s_sub, s_sup = self._basis(mach)
        return self.a0 * s_sub + self.b0 * s_sup

    def intercept(self, mach: np.ndarray | float) -> np.ndarray:
        """C_L at alpha = 0."""
        return self.cl0 + self.c1 * np.asarray(mach, float)

    def cl(self, alpha_rad: np.ndarray | float, mach: np.ndarray | float) -> np.ndarray:
        return self.intercept(mach) + np.asarray(alpha_rad, float) * self.slope(mach)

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
        return (np.asarray(cl, float) - self.intercept(mach)) / s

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
        if self.form == "mach_linear":
            # One flight Mach only: the Mach terms are undetermined, minimum-norm lstsq on
            # centred Mach keeps them at zero.
            dm = m - m.mean()
            cols = [np.ones_like(a), dm, a, a * dm]
            coef, *_ = np.linalg.lstsq(np.column_stack(cols), cl, rcond=1e-10)
            c0, c1, a0, a1 = (float(c) for c in coef[:4])
            self.c1, self.a1 = c1, a1
            self.cl0, self.a0 = c0 - c1 * float(m.mean()), a0 - a1 * float(m.mean())
            self.b0 = self.a0
            return self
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
