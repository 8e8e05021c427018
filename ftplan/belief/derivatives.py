"""Closed-form posterior of the gradient of Cm (stability and control derivatives with error bars).

The derivative of a GP is a GP (R&W sec. 9.4): with Cm = m(x) + g(x), g ~ GP(0, k) on scaled
inputs z = (x - lower) / span (an affine map, so dz_d/dx_d = 1 / span_d),

    E[dCm/dx_d]   = dm/dx_d + (1/span_d)  sum_i dk(z, Z_i)/dz_d alpha_i
    Var[dCm/dx_d] = (1/span_d^2) (d2k(z, z')/dz_d dz'_d |_{z'=z} - b_d^T Ky^-1 b_d),
    b_d,i         = dk(z, Z_i)/dz_d.

For Matern-5/2 with r^2 = sum_d (dz_d / l_d)^2 and k = s2 (1 + sqrt5 r + 5/3 r^2) e^(-sqrt5 r):
dk/dz_d = -(5/3) s2 (1 + sqrt5 r) e^(-sqrt5 r) dz_d / l_d^2 (0 at r = 0), and the prior variance
of the derivative is d2k/dz_d dz'_d at r = 0 = (5/3) s2 / l_d^2. The kernel is twice
differentiable, so both are exact; the prior mean is differentiated analytically as well.
With a trend kernel term h(x)^T B h(x') (belief/trend.py) its slope is added to b_d and
dh^T B dh to the prior variance: the trend's coefficients and the GP in one posterior.
With a least-squares trend (gp.trend_fit: wls, belief/wlstrend.py) the prior mean's slope
carries dh^T beta-hat and the variance adds r_d^T Cov_beta r_d, r_d = dh*/dx_d - H^T K^-1 dk*/dx_d.
Everything is returned in physical units of the state (per rad, per rad/s, ...).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ftplan.belief import STATE_NAMES
from ftplan.belief.mean import MorelliMean
from ftplan.belief.trend import TrendKernel
from ftplan.belief.wlstrend import TrendMean, coefficient_variance
from ftplan.core.errors import NumericalError

if TYPE_CHECKING:
    from ftplan.belief.gp import GPBelief

_SQRT5 = float(np.sqrt(5.0))
_BLOCK = 256  # test points per batch


def dims_index(dims: Sequence[int | str]) -> list[int]:
    """State columns by index or by name in STATE_NAMES (e.g. "alpha_rad")."""
    out = []
    for d in dims:
        if isinstance(d, str):
            if d not in STATE_NAMES:
                raise ValueError(f"unknown state {d!r}: choose from {', '.join(STATE_NAMES)}")
            out.append(STATE_NAMES.index(d))
        else:
            if not 0 <= int(d) < len(STATE_NAMES):
                raise ValueError(f"state index {d} out of range 0..{len(STATE_NAMES) - 1}")
            out.append(int(d))
    return out


def mean_gradient(mean: object, states: np.ndarray) -> np.ndarray:
    """d m / d x (n, 8) of the prior mean, in closed form: the mean's own `gradient(states)`
    if it has one, else (Morelli) the polynomial's derivative.

    Morelli: Cm = t0 + t1 a + t2 qt + t3 de + t4 a qt + t5 a^2 qt + t6 a^2 de + t7 a^3 qt
    + t8 a^3 de + t9 a^4 with qt = q cbar / (2V), V = sqrt(2 qbar / rho); qt carries the
    dependence on q, qbar and rho.
    """
    x = np.atleast_2d(np.asarray(states, float))
    if isinstance(mean, TrendMean):  # m(x) + h(x)^T beta-hat
        return mean_gradient(mean.base, x) + mean.trend.state_gradient(x)
    own = getattr(mean, "gradient", None)
    if callable(own):  # a mean type that knows its own slope (other mean options)
        return np.asarray(own(x), float)
    grad = np.zeros_like(x)
    if not isinstance(mean, MorelliMean):
        raise NumericalError(f"no closed-form gradient for prior mean {type(mean).__name__}")
    t = mean.theta
    a, de, q = x[:, 6], x[:, 7], x[:, 4]
    qt = q * mean.mean_chord_ft / (2.0 * mean.airspeed_fps(x))
    a2, a3 = a * a, a * a * a
    dm_dqt = t[2] + t[4] * a + t[5] * a2 + t[7] * a3
    grad[:, 6] = (
        t[1]
        + t[4] * qt
        + 2 * t[5] * a * qt
        + 2 * t[6] * a * de
        + 3 * t[7] * a2 * qt
        + 3 * t[8] * a2 * de
        + 4 * t[9] * a3
    )
    grad[:, 7] = t[3] + t[6] * a2 + t[8] * a3
    # qt = q cbar / (2 sqrt(2 qbar / rho)): dqt/dq = qt / q, dqt/dqbar = -qt / (2 qbar),
    # dqt/drho = qt / (2 rho) (away from the guards in MorelliMean.airspeed_fps).
    grad[:, 4] = dm_dqt * mean.mean_chord_ft / (2.0 * mean.airspeed_fps(x))
    grad[:, 2] = dm_dqt * (-qt / (2.0 * np.maximum(x[:, 2], 1e-9)))
    grad[:, 1] = dm_dqt * (qt / (2.0 * np.maximum(x[:, 1], 1e-12)))
    return grad


def _kernel_gradient(belief: GPBelief, zs: np.ndarray, dims: list[int]) -> np.ndarray:
    """b (len(dims), n_train, m): d k(z*, Z_i) / d z*_d for every test point z* (scaled units)."""
    kern = belief.kernel
    ls = kern.length_scales
    diff = zs[None, :, :] - belief.train_scaled[:, None, :]  # (n, m, D)
    r = np.sqrt(np.einsum("nmd,nmd->nm", diff / ls, diff / ls))
    g = kern.slope(r)  # the Matern's, with its broad part (belief/kernel.py)
    b = np.stack([g * diff[:, :, d] / ls[d] ** 2 for d in dims])
    if isinstance(kern, TrendKernel):  # + d/dz h(x)^T B h(X_i) (belief/trend.py)
        b += np.stack([kern.gradient_cross(zs, belief.train_scaled, d) for d in dims])
    return b


def posterior_gradient(
    belief: GPBelief, states: np.ndarray, dims: Sequence[int | str]
) -> tuple[np.ndarray, np.ndarray]:
    """Posterior mean and variance of dCm/dx_d at states (m, 8) for each d in dims.

    Returns (mean_grad, var_grad), both (m, len(dims)), in physical units of the state
    (e.g. per rad for "alpha_rad"); var_grad is the latent (noise-free) variance.
    """
    xs = np.atleast_2d(np.asarray(states, float))
    idx = dims_index(dims)
    if xs.shape[1] != belief.x.shape[1]:
        raise ValueError(f"states must be (m, {belief.x.shape[1]}), got {xs.shape}")
    own = getattr(belief, "posterior_gradient", None)
    if callable(own):  # the sparse belief's, on its inducing features (belief/sparse.py)
        return own(xs, idx)
    chol = belief.cholesky
    # Ky^-1 (y - m(X)) from public parts only (R&W Alg. 2.1 step 3)
    alpha = sla.cho_solve((chol, True), belief.y - belief.mean(belief.x), check_finite=False)
    if belief.scaling.mach_warp is not None and 0 in idx:  # dz/dM is not 1 / span there
        raise ValueError("Mach derivatives of a belief with gp.mach_warp are not implemented")
    span = belief.scaling.span[idx]
    prior = belief.kernel.slope_prior / belief.kernel.length_scales[idx] ** 2
    trend = belief.kernel if isinstance(belief.kernel, TrendKernel) else None
    mean = mean_gradient(belief.mean, xs)[:, idx]
    var = np.empty_like(mean)
    for lo in range(0, xs.shape[0], _BLOCK):  # bound the (n, block, 8) difference cube
        sl = slice(lo, lo + _BLOCK)
        b = _kernel_gradient(belief, belief.scaled(xs[sl]), idx)  # (k, n, m)
        mean[sl] += np.einsum("knm,n->mk", b, alpha) / span
        k, n, m = b.shape
        v = sla.solve_triangular(
            chol, b.transpose(1, 0, 2).reshape(n, k * m), lower=True, check_finite=False
        )
        explained = np.einsum("ij,ij->j", v, v).reshape(k, m).T  # (m, k)
        pri = np.broadcast_to(prior[None, :], explained.shape).copy()
        if trend is not None:  # the trend's own prior variance of the slope
            zs = belief.scaled(xs[sl])
            pri += np.column_stack([trend.gradient_prior(zs, d) for d in idx])
        var[sl] = np.maximum(pri - explained, 0.0) / span**2
        if isinstance(belief.mean, TrendMean):  # + r_d^T Cov_beta r_d, in physical units
            vs = v.reshape(n, k, m)
            for j, d in enumerate(idx):
                dh = belief.mean.trend.basis.gradient(xs[sl], d)
                var[sl, j] += coefficient_variance(
                    belief.mean, chol, belief.x, dh, vs[:, j] / span[j]
                )
    return mean, var
