"""wIVR under the sparse belief (belief/sparse.py), batched over candidates as the exact path
(acquisition.py) is.

The sparse posterior is itself a GP, with covariance (Titsias 2009's predictive)

    Sigma(p, q) = k(p, q) - phi_p^T phi_q + psi_p^T psi_q,   phi = Lz^-1 k(Z, .), psi = La^-1 phi,

and a candidate's hypothetical noisy observations at states C condition it exactly as on the
exact path (R&W eq. 2.24 with the current posterior as the prior):

    dvar_a(g) = s_a(g)^T (S_a + sigma_n^2 I)^-1 s_a(g),  S_a = Sigma(C, C),  s_a(g) = Sigma(C, g).

With Z = X this is the exact wIVR. (Updating only q(u), A' = A + beta Phi_C Phi_C^T, i.e.
tr(S^-1 W^T C W) with S = sigma_n^2 I + Phi_C^T A^-1 Phi_C, credits a candidate only with what
the inducing inputs can carry: it differed from the exact GP's J_acq by 20-50% at n = 2,000-3,000
with M = 600-1,500, while the form here stays within a few %, `python -m ftplan.bench scale`.)
Sigma = K - w^T w with w = L^T phi = B K(Z, .), L L^T = R = I - A^-1, B = L^T Lz^-1 made once
per belief; the plan's one large step is w for the grid and the union U of all candidates'
distinct states and Sigma(U, G) = K(U, G) - w_U^T w_G, O(M^2 (N + |U|)), independent of n, all
numpy gemms and ufuncs (they release the GIL), so U's rows run in two halves at once
(core/threads.py); per candidate a Cholesky of S_a and one solve against its rows of
Sigma(U, G). Repeated states are merged exactly (noise / count), as on the exact path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ftplan.core.threads import in_two_halves
from ftplan.planners.candidate_states import candidate_union, reductions

if TYPE_CHECKING:
    from ftplan.belief.sparse import SparseGPBelief


def sparse_wivr(
    belief: SparseGPBelief,
    trajectories: list[np.ndarray],
    grid: np.ndarray,
    combine: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(dvar (A, N_eval), current latent variance at the grid (N_eval,)); with `combine`
    (T, N_eval) of the functionals C f(grid) instead (candidate_states.reductions)."""
    zg = belief.scaled(grid)
    n_eval = zg.shape[0]
    if not trajectories:
        if combine is not None:
            raise ValueError("functional targets are planned over candidates")
        return np.zeros((0, n_eval)), belief.latent_variance(grid)
    zu, groups = candidate_union(belief, trajectories)
    w, cross = _factor_and_cross(belief, zg, zu)
    return reductions(
        belief.kernel, zg, zu, groups, w, belief.noise_variance, belief.jitter, combine, cross
    )


def _factor_and_cross(
    belief: SparseGPBelief, zg: np.ndarray, zu: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(w = B K(Z, [G U]) (M, N + |U|), Sigma(U, G) (|U|, N)), U's rows in two halves at once.
    w is Fortran-ordered (the transpose of C-ordered K([G U], Z) B^T): each state's column
    contiguous, so a candidate's columns are a block, not a gather."""
    kern, zi, cmap_t = belief.kernel, belief.inducing_scaled, belief.covariance_map().T
    n_eval, u = zg.shape[0], zu.shape[0]
    wt = np.empty((n_eval + u, belief.m))
    np.matmul(kern(zg, zi), cmap_t, out=wt[:n_eval])
    w_grid = wt[:n_eval].T
    cross = np.empty((u, n_eval))

    def rows(lo: int, hi: int) -> None:
        w_u = wt[n_eval + lo : n_eval + hi]
        np.matmul(kern(zu[lo:hi], zi), cmap_t, out=w_u)
        np.matmul(w_u, w_grid, out=cross[lo:hi])
        np.subtract(kern(zu[lo:hi], zg), cross[lo:hi], out=cross[lo:hi])

    in_two_halves(rows, u)
    return wt.T, cross
