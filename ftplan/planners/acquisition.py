"""wIVR acquisition: evaluation grid, weights and exact variance reductions (paper Sec. III, IV-D).

For candidate a with trajectory Z_a, the reduction of the latent posterior variance at grid point
g from hypothetically conditioning on noisy observations at Z_a is (R&W eq. 2.24, applied to the
current posterior as the prior):

    dvar_a(g) = s_a(g)^T (S_a + sigma_n^2 I)^-1 s_a(g),
    S_a = K(Z,Z) - K(Z,X) Ky^-1 K(X,Z),   s_a(g) = K(Z,g) - K(Z,X) Ky^-1 K(X,g).

Batched: with L = chol(Ky), W = L^-1 K(X,G) and V = L^-1 K(X,U) for the union U of all
candidates' distinct states, S_a = K(Z_a,Z_a) - V_a^T V_a and s_a = K(G,Z_a) - W^T V_a, all BLAS.
Repeated states are merged exactly: k noisy copies of one state condition the GP like one
observation with noise sigma_n^2 / k. Different candidates share states (same Mach and pull
rate -> same steady and pull-up samples), so U is much smaller than the sum of trajectory lengths.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ftplan.belief.cholesky import lower_solve
from ftplan.core.atmosphere import DEG, density_slugft3, dynamic_pressure_psf
from ftplan.core.errors import ConfigError
from ftplan.core.threads import one_blas_thread
from ftplan.planners.candidate_states import candidate_union, reductions
from ftplan.planners.sparse_wivr import sparse_wivr

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import Settings


def evaluation_grid(settings: Settings, models: AeroModels) -> np.ndarray:
    """The (6 x 13 x 5 = 390, 8) grid of Sec. IV-D: Mach-major, then alpha, then Q.

    Per Mach slice: rho and qbar from the ISA at the reference altitude, de = trim(qbar),
    P = R = 0; alpha and Q from the configured spans (deg, deg/s) converted to rad, rad/s.
    """
    eg = settings.evaluation_grid
    h = settings.flight.reference_altitude_ft
    rho = float(density_slugft3(h))
    rows = []
    for mach in eg.mach.values():
        qbar = float(dynamic_pressure_psf(mach, h))
        de = float(models.trim.de_rad(qbar))
        for alpha in eg.alpha_deg.values():
            for q in eg.q_deg_s.values():
                rows.append((mach, rho, qbar, 0.0, q * DEG, 0.0, alpha * DEG, de))
    return np.array(rows, dtype=float)


def grid_size(settings: Settings) -> int:
    eg = settings.evaluation_grid
    return len(eg.mach.values()) * len(eg.alpha_deg.values()) * len(eg.q_deg_s.values())


def grid_weights(
    settings: Settings,
    grid: np.ndarray | None = None,
    trajectories: Sequence[np.ndarray] | None = None,
) -> np.ndarray:
    """w_i of wIVR, summing to 1: uniform, reachable (needs the grid and the candidates'
    trajectories), or the configured list (normalised to sum 1)."""
    n = grid_size(settings)
    w = settings.evaluation_grid.weights
    if w == "reachable":
        if grid is None or trajectories is None:
            raise ConfigError("evaluation_grid.weights: reachable needs the candidates")
        return reachable_weights(settings, grid, trajectories)
    if isinstance(w, str):
        return np.full(n, 1.0 / n)
    arr = np.asarray(w, float)
    where = f"{settings.source or 'settings'}: evaluation_grid.weights"
    if arr.size != n:
        raise ConfigError(f"{where}: need {n} weights (one per grid point), got {arr.size}")
    if np.any(~np.isfinite(arr)) or np.any(arr < 0) or arr.sum() <= 0:
        raise ConfigError(f"{where}: weights must be finite, non-negative and not all zero")
    return arr / arr.sum()


def reachable_weights(
    settings: Settings, grid: np.ndarray, trajectories: Sequence[np.ndarray]
) -> np.ndarray:
    """Uniform over the grid points some candidate can reach, 0 elsewhere (ftplan, issue 9).

    A point (M, alpha, Q) is reachable if a candidate flown at that Mach has a synthesized
    state within half a grid step of it in alpha and in Q (so the ~79% of the 390 points that
    no porpoise of Table II comes near, e.g. alpha <= -8 deg, no longer dominate J_acq and U).
    """
    eg = settings.evaluation_grid
    half_a, half_q = eg.alpha_deg.step * DEG / 2, eg.q_deg_s.step * DEG / 2
    states = np.vstack([np.atleast_2d(t) for t in trajectories])
    reach = np.zeros(grid.shape[0], dtype=bool)
    for mach in np.unique(grid[:, 0]):
        at = states[np.isclose(states[:, 0], mach, atol=0.02)]
        rows = np.flatnonzero(np.isclose(grid[:, 0], mach))
        if at.size == 0:
            continue
        d_alpha = np.abs(grid[rows, 6][:, None] - at[None, :, 6]) <= half_a
        d_q = np.abs(grid[rows, 4][:, None] - at[None, :, 4]) <= half_q
        reach[rows] = np.any(d_alpha & d_q, axis=1)
    if not reach.any():
        raise ConfigError("evaluation_grid.weights: reachable: no candidate reaches the grid")
    return reach / reach.sum()


def weighted_uncertainty(variance: np.ndarray, weights: np.ndarray) -> float:
    """U = sum_i w_i sigma^2(e_i) over the evaluation grid (facts.md section 1)."""
    variance = np.asarray(variance, dtype=float)
    weights = np.asarray(weights, dtype=float)
    if variance.shape != weights.shape:
        raise ValueError(f"variance {variance.shape} and weights {weights.shape} differ")
    return float(weights @ variance)


def uncertainty(belief: GPBelief, grid: np.ndarray, weights: np.ndarray) -> float:
    """U of a belief: its posterior variance on the grid, weighted."""
    return weighted_uncertainty(belief.predict(grid)[1], weights)


def j_acq(dvar: np.ndarray, weights: np.ndarray, var_state: np.ndarray | None = None) -> np.ndarray:
    """J_acq(a) = sum_i w_i dvar_{a,i} for each candidate row of dvar (A, N_eval).

    In the search tree the variance state var_state (N_eval,) caps each reduction (Sec. III):
    J_acq(s, a) = sum_i w_i min(dvar_{a,i}, var_{s,i}).
    """
    dvar = np.asarray(dvar, float)
    if var_state is not None:
        dvar = np.minimum(dvar, var_state)
    return dvar @ np.asarray(weights, float)


def variance_reductions(
    belief: GPBelief, trajectories: list[np.ndarray], grid: np.ndarray
) -> np.ndarray:
    """Exact dvar (A, N_eval): posterior-variance reduction at each grid point per candidate."""
    return wivr(belief, trajectories, grid)[0]


def wivr(
    belief: GPBelief,
    trajectories: list[np.ndarray],
    grid: np.ndarray,
    combine: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(dvar (A, N_eval), current posterior variance at the grid (N_eval,)) in one pass; with
    `combine` (T, N_eval) the same for the linear functionals C f(grid) (a program's targets,
    candidate_states.reductions)."""
    with one_blas_thread():
        return _wivr(belief, trajectories, grid, combine)


def _wivr(
    belief: GPBelief,
    trajectories: list[np.ndarray],
    grid: np.ndarray,
    combine: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    if getattr(belief, "kind", "exact") == "sparse":  # the SGPR belief (issue 23)
        return sparse_wivr(belief, trajectories, grid, combine)
    kern = belief.kernel
    chol = belief.cholesky
    zt = belief.train_scaled
    zg = belief.scaled(grid)
    n_eval = zg.shape[0]

    if not trajectories:
        if combine is not None:
            raise ValueError("functional targets are planned over candidates")
        w = sla.solve_triangular(chol, kern(zt, zg), lower=True, check_finite=False)
        return np.zeros((0, n_eval)), np.maximum(kern.diag(zg) - np.einsum("ij,ij->j", w, w), 0)

    zu, groups = candidate_union(belief, trajectories)

    # [W V] = L^-1 K(X, [G U]): the one O(n^2 (N_eval + |U|)) step, a single triangular solve
    # (R&W Alg. 2.1 step 5); W is the grid's share, reused for every candidate.
    wv = lower_solve(chol, kern(zt, np.vstack([zg, zu])))
    return reductions(kern, zg, zu, groups, wv, belief.noise_variance, belief.jitter, combine)
