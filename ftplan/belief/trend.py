"""An explicit-basis trend in the GP: the trim-referenced equation-error model of Cm with its
coefficients integrated out (Rasmussen & Williams sec. 2.7).

    Cm(x) = h(x)^T beta + g(x),  beta ~ N(b, B),  g ~ GP(0, k)
    =>  Cm ~ GP(h^T b, k(x, x') + h(x)^T B h(x'))                       (R&W eq. 2.39)

so the trend is an added kernel term (TrendKernel) and everything built on the kernel (exact
posterior, block updates, derivatives, hyperparameter fitting) sees it unchanged; as B grows
this tends to the vague-prior result of R&W eqs. 2.41-2.43. b = 0 here (a vague prior centred
on no effect), B = diag(prior_sd^2), a settings value (gp.trend_prior_sd).

Basis, in increments from each maneuver's own trim (alpha0, de0): the measured total pitching
moment about the CG is ~0 in trimmed flight, so there is no intercept:

    h = [da, dde, qhat] (+ the same times (M - mach_ref) with `mach_terms`)
    da = alpha - alpha0, dde = de - de0, qhat = q cbar / (2V), V = sqrt(2 qbar / rho).

`quasi_static` (gp.trend: trim_qs) writes the elevator as its maneuver's quasi-static schedule
plus the rest: h = [da, dde - s da, qhat], s = d(de)/d(alpha) by least squares over the
maneuver's own states (no Cm). The same three coefficients in another order:
    Cm_a da + Cm_de dde = (Cm_a + s Cm_de) da + Cm_de (dde - s da),
but the first is now one coefficient for every maneuver, the moment along the elevator schedule
the pilot flew (~0: a slow pull has q-dot ~ 0, so the measured moment is ~0 along it), where
the plain basis has to carry Cm_a and Cm_de separately, -0.94 to -0.99 correlated in da and
dde, to a condition whose s differs (static margin changes with Mach). Cm_alpha at a state is
then c_1 - s c_2, with s of the nearest maneuver (Mach-dependent through the schedules).

`mach_increment` (gp.trend_mach_increment) appends dM = M - M0, M0 the trim Mach of the
nearest maneuver: the speed term of the classic equation-error model (Cm_u u-hat), the
moment of a Mach drift during a maneuver (no coefficient is shared with the Mach terms).

No p-hat or r-hat: a symmetric aircraft's Cm is even in the lateral rates, so a linear term
is zero by symmetry (the inertial coupling is already in the measured Cm).

A state does not carry its maneuver's trim, so TrimTable keeps the trim of every recorded
maneuver with its flight condition and gives each state the trim of the nearest one in
(Mach, log rho): exact for the recorded maneuvers (each flies one condition), piecewise
constant elsewhere, and without slope, so the derivatives in alpha, de and q are the
coefficients whatever trim a state is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.scaling import InputScaling
from ftplan.core.errors import NumericalError
from ftplan.core.state import STATE_NAMES

if TYPE_CHECKING:
    from ftplan.settings import Settings

MACH, RHO, QBAR, Q, ALPHA, DE = 0, 1, 2, 4, 6, 7
# nearest-trim metric: 0.05 Mach ~ 10% in rho (an event spans ~0.07 Mach and ~5% in rho;
# the T-38 events are >= 0.17 Mach or >= 30% in rho apart)
_TRIM_MACH_UNIT, _TRIM_LOG_RHO_UNIT = 0.05, 0.1


@dataclass(frozen=True)
class TrimTable:
    """Trim (alpha0, de0) of each recorded maneuver at its flight condition (Mach, rho), and
    its elevator schedule s = d(de)/d(alpha) (a 5th column; tables stored before have 4)."""

    table: np.ndarray  # (k, 4 or 5): mach, rho, alpha0, de0[, s]

    def __post_init__(self) -> None:
        t = np.atleast_2d(np.asarray(self.table, float))
        if t.shape[1] not in (4, 5) or t.shape[0] == 0 or not np.all(np.isfinite(t)):
            raise ValueError("a trim table needs finite rows (mach, rho, alpha0, de0[, s])")
        object.__setattr__(self, "table", t)

    @classmethod
    def from_maneuvers(
        cls, states: list[np.ndarray], times: list[np.ndarray], seconds: float
    ) -> TrimTable:
        """The mean state over each maneuver's first `seconds` (steady flight before the pull;
        at least one sample): an input known before the maneuver, not a measured Cm."""
        rows = []
        for x, t in zip(states, times, strict=True):
            x = np.atleast_2d(np.asarray(x, float))
            t = np.asarray(t, float)
            first = x[t - t[0] <= seconds] if t.size else x[:1]
            first = first if len(first) else x[:1]
            a0, de0 = first[:, ALPHA].mean(), first[:, DE].mean()
            da, dde = x[:, ALPHA] - a0, x[:, DE] - de0
            s = float(da @ dde / (da @ da)) if da @ da > 0 else 0.0  # no intercept, as h
            rows.append([first[:, MACH].mean(), first[:, RHO].mean(), a0, de0, s])
        return cls(np.array(rows, float))

    def _nearest(self, states: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(states)
        dm = (x[:, None, MACH] - self.table[None, :, 0]) / _TRIM_MACH_UNIT
        rho = np.maximum(x[:, None, RHO], 1e-12)
        dr = np.log(rho / self.table[None, :, 1]) / _TRIM_LOG_RHO_UNIT
        return np.argmin(dm * dm + dr * dr, axis=1)

    def maneuver(self, states: np.ndarray) -> np.ndarray:
        """Index of the nearest recorded maneuver per row (its own, for a recorded state)."""
        return self._nearest(states)

    def lookup(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(alpha0, de0) per row: the trim of the nearest recorded condition."""
        k = self._nearest(states)
        return self.table[k, 2], self.table[k, 3]

    def trim_mach(self, states: np.ndarray) -> np.ndarray:
        """M0 per row: the trim Mach of the nearest recorded condition."""
        return self.table[self._nearest(states), 0]

    def schedule(self, states: np.ndarray) -> np.ndarray:
        """s = d(de)/d(alpha) per row: the elevator schedule of the nearest recorded maneuver."""
        if self.table.shape[1] < 5:
            raise NumericalError("this trim table has no elevator schedules (gp.trend: trim_qs)")
        return self.table[self._nearest(states), 4]


@dataclass(frozen=True)
class TrendBasis:
    """h(x) of the module docstring, and its gradient in the state."""

    trims: TrimTable
    mean_chord_ft: float
    mach_terms: bool = False
    mach_ref: float = 0.7  # centre of the T-38 events (M0.44-0.89)
    quasi_static: bool = False  # h = [da, dde - s da, qhat] (module docstring)
    mach_increment: bool = False  # h += [M - M0]

    @property
    def names(self) -> tuple[str, ...]:
        base = ("d_alpha_sched", "d_de_off_sched", "qhat") if self.quasi_static else (
            "d_alpha", "d_de", "qhat")  # fmt: skip
        names = base + tuple(f"{n}*dM" for n in base) if self.mach_terms else base
        return names + ("d_mach",) if self.mach_increment else names

    @property
    def size(self) -> int:
        return len(self.names)

    def _parts(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        a0, de0 = self.trims.lookup(x)
        v = np.sqrt(2.0 * np.maximum(x[:, QBAR], 1e-9) / np.maximum(x[:, RHO], 1e-12))
        qhat = x[:, Q] * self.mean_chord_ft / (2.0 * v)
        return x[:, ALPHA] - a0, x[:, DE] - de0, qhat, x[:, MACH] - self.mach_ref

    def features(self, states: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(states, float))
        da, dde, qh, dm = self._parts(x)
        if self.quasi_static:
            dde = dde - self.trims.schedule(x) * da
        cols = [da, dde, qh]
        if self.mach_terms:
            cols += [da * dm, dde * dm, qh * dm]
        if self.mach_increment:
            cols.append(x[:, MACH] - self.trims.trim_mach(x))
        return np.column_stack(cols)

    def gradient(self, states: np.ndarray, dim: int) -> np.ndarray:
        """d h / d x_dim (n, size) in physical units (the trim lookup has no slope)."""
        g = self._gradient(np.atleast_2d(np.asarray(states, float)), dim)
        if not self.mach_increment:
            return g
        return np.column_stack([g, np.full(len(g), 1.0 if dim == MACH else 0.0)])

    def _gradient(self, x: np.ndarray, dim: int) -> np.ndarray:
        da, dde, qh, dm = self._parts(x)
        zero = np.zeros(len(x))
        if dim == ALPHA:  # the schedule s (nearest maneuver's) has no slope, as the trims
            s = self.trims.schedule(x) if self.quasi_static else zero
            g = [np.ones(len(x)), -s, zero]
        elif dim == DE:
            g = [zero, np.ones(len(x)), zero]
        elif dim == Q:  # qhat = q cbar / (2V)
            v = np.sqrt(2.0 * np.maximum(x[:, QBAR], 1e-9) / np.maximum(x[:, RHO], 1e-12))
            g = [zero, zero, self.mean_chord_ft / (2.0 * v)]
        elif dim == QBAR:  # V ~ qbar^(1/2): d qhat / d qbar = -qhat / (2 qbar)
            g = [zero, zero, -qh / (2.0 * np.maximum(x[:, QBAR], 1e-9))]
        elif dim == RHO:  # V ~ rho^(-1/2): d qhat / d rho = qhat / (2 rho)
            g = [zero, zero, qh / (2.0 * np.maximum(x[:, RHO], 1e-12))]
        else:
            g = [zero, zero, zero]
        if not self.mach_terms:
            return np.column_stack(g)
        if dim == MACH:
            if self.quasi_static:
                dde = dde - self.trims.schedule(x) * da
            return np.column_stack([zero, zero, zero, da, dde, qh])
        return np.column_stack(g + [gi * dm for gi in g])


@dataclass(frozen=True)
class TrendKernel:
    """k(z, z') + h(x)^T B h(x') on scaled inputs z (x = scaling.inverse(z)): a drop-in for
    Matern52ARD (same call, diag, length_scales, signal_variance)."""

    base: Matern52ARD
    basis: TrendBasis
    prior_sd: np.ndarray  # (size,): B = diag(prior_sd^2)
    scaling: InputScaling

    def __post_init__(self) -> None:
        sd = np.asarray(self.prior_sd, float).ravel()
        if sd.size != self.basis.size or np.any(~np.isfinite(sd)) or np.any(sd <= 0):
            raise ValueError(f"trend prior sd needs {self.basis.size} positive values")
        object.__setattr__(self, "prior_sd", sd)

    @property
    def length_scales(self) -> np.ndarray:
        return self.base.length_scales

    @property
    def signal_variance(self) -> float:
        return self.base.signal_variance

    @property
    def prior_variance(self) -> float:
        return self.base.prior_variance

    def slope(self, r: np.ndarray) -> np.ndarray:
        return self.base.slope(r)

    @property
    def slope_prior(self) -> float:
        return self.base.slope_prior

    def with_base(self, base: Matern52ARD) -> TrendKernel:
        return TrendKernel(base, self.basis, self.prior_sd, self.scaling)

    def features(self, z: np.ndarray) -> np.ndarray:
        """h at scaled inputs, each column times its prior sd: H B H'^T = F F'^T."""
        return self.basis.features(self.scaling.inverse(z)) * self.prior_sd

    def trend_cov(self, z: np.ndarray) -> np.ndarray:
        f = self.features(z)
        return f @ f.T

    def __call__(self, a: np.ndarray, b: np.ndarray | None = None) -> np.ndarray:
        k = self.base(a, b)
        fa = self.features(a)
        fb = fa if b is None else self.features(b)
        k += fa @ fb.T
        return k

    def diag(self, z: np.ndarray) -> np.ndarray:
        f = self.features(z)
        return self.base.diag(z) + np.einsum("ij,ij->i", f, f)

    def gradient_cross(self, z: np.ndarray, train_z: np.ndarray, dim: int) -> np.ndarray:
        """d/dz_dim of the trend term h(x)^T B h(X_i): (n_train, m), per scaled unit."""
        span = self.scaling.span[dim]
        gs = self.basis.gradient(self.scaling.inverse(z), dim) * self.prior_sd * span
        return self.features(train_z) @ gs.T

    def gradient_prior(self, z: np.ndarray, dim: int) -> np.ndarray:
        """d2/dz dz' of the trend term at z' = z: (m,), per scaled unit squared."""
        gs = self.basis.gradient(self.scaling.inverse(z), dim) * self.prior_sd
        return np.einsum("ij,ij->i", gs, gs) * self.scaling.span[dim] ** 2


def trend_from_settings(
    settings: Settings, trims: TrimTable | None, scaling: InputScaling, base: Matern52ARD
) -> TrendKernel | None:
    """gp.trend as a kernel term around `base` (None for gp.trend: none)."""
    gp = settings.gp
    if gp.trend == "none":
        return None
    if trims is None:
        raise NumericalError(f"gp.trend: {gp.trend} needs each maneuver's trim (none given)")
    mach = gp.trend == "trim_mach"
    qs = gp.trend == "trim_qs"
    dm = gp.trend_mach_increment
    basis = TrendBasis(
        trims, settings.aircraft.mean_chord_ft, mach_terms=mach, quasi_static=qs, mach_increment=dm
    )
    sd = np.asarray(gp.trend_prior_sd, float)
    sd = np.concatenate([sd, sd]) if mach else sd
    sd = np.append(sd, gp.trend_mach_increment_prior_sd) if dm else sd
    return TrendKernel(base, basis, sd, scaling)


def coefficient_posterior(
    kernel: TrendKernel, train_z: np.ndarray, chol: np.ndarray, alpha: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Posterior mean and covariance of beta given the data (b = 0, R&W eq. 2.42 in the
    integrated-out form): mean = B H^T K^-1 r, cov = B - B H^T K^-1 H B, with K the whole
    covariance (trend term and noise included), r = y - m(X), alpha = K^-1 r."""
    import scipy.linalg as sla

    f = kernel.features(train_z)  # H diag(sd)
    sd = kernel.prior_sd
    mean = sd * (f.T @ alpha)
    v = sla.solve_triangular(chol, f, lower=True, check_finite=False)
    cov = np.outer(sd, sd) * (np.eye(len(sd)) - v.T @ v)
    return mean, cov


def trend_coefficients(belief: object) -> dict[str, dict[str, float]] | None:
    """{name: {mean, sd}} of the trend's coefficients in a fitted belief (None without one):
    the joint posterior, or a least-squares trend's beta-hat and Cov_beta (belief/wlstrend.py)."""
    from ftplan.belief.wlstrend import TrendMean  # it imports this module

    kern = getattr(belief, "kernel", None)
    mean_fn = getattr(belief, "mean", None)
    if isinstance(mean_fn, TrendMean):
        t = mean_fn.trend
        sds = np.sqrt(np.maximum(np.diag(t.cov), 0.0))
        return {
            n: {"mean": float(m), "sd": float(v)}
            for n, m, v in zip(t.basis.names, t.coef, sds, strict=True)
        }
    if not isinstance(kern, TrendKernel):
        return None
    import scipy.linalg as sla

    b = belief  # a GPBelief (not imported: gp.py imports this module)
    alpha = sla.cho_solve((b.cholesky, True), b.y - b.mean(b.x), check_finite=False)  # type: ignore[attr-defined]
    mean, cov = coefficient_posterior(kern, b.train_scaled, b.cholesky, alpha)  # type: ignore[attr-defined]
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return {
        n: {"mean": float(m), "sd": float(v)}
        for n, m, v in zip(kern.basis.names, mean, sd, strict=True)
    }


def trim_table(states: list[np.ndarray], times: list[np.ndarray], settings: Settings) -> TrimTable:
    """Each maneuver's trim over its first gp.trend_trim_seconds (belief/trend.py)."""
    return TrimTable.from_maneuvers(states, times, settings.gp.trend_trim_seconds)


def maneuver_trims(tels: list, settings: Settings) -> TrimTable | None:
    """trim_table of recordings (Telemetry), or None when gp.trend is none."""
    if settings.gp.trend == "none":
        return None
    states = [np.column_stack([t[k] for k in STATE_NAMES]) for t in tels]
    return trim_table(states, [np.asarray(t["time_s"], float) for t in tels], settings)
