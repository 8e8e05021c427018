"""The candidates' states as the wIVR sees them (exact and sparse alike): the union U of their
distinct scaled states, each candidate's rows of U with multiplicities (k noisy copies of one
state condition the GP like one observation with noise sigma_n^2 / k), and the jittered Cholesky
of a candidate's hypothetical-conditioning covariance; and, given the posterior covariance among
grid and states as K - V^T V (V from the exact or the sparse belief), every candidate's variance
reductions (R&W eq. 2.24 with the current posterior as the prior)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ftplan.belief.cholesky import lower_solve
from ftplan.core.errors import NumericalError

if TYPE_CHECKING:
    from ftplan.belief.gp import GPBelief
    from ftplan.belief.kernel import Matern52ARD

# States closer than this in scaled [0, 1] units are treated as the same point (round-off only).
_MERGE_RESOLUTION = 1e-10


def candidate_union(
    belief: GPBelief, trajectories: list[np.ndarray]
) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """(zu, groups): the distinct scaled states U of all candidates, numbered in order of first
    appearance, and per candidate its rows of U and their multiplicities (module doc)."""
    # Union U of distinct states over all candidates (exact merge of repeats, see module doc).
    scaled = [belief.scaled(np.atleast_2d(t)) for t in trajectories]
    sizes = np.array([s.shape[0] for s in scaled])
    if sizes.min() == 0:
        raise NumericalError("a candidate trajectory has no states")
    allz = np.vstack(scaled)
    if not np.all(np.isfinite(allz)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(allz), axis=1))[0])
        owner_bad = int(np.searchsorted(np.cumsum(sizes), bad, side="right"))
        raise NumericalError(f"candidate {owner_bad} has non-finite states (check the aero fit)")
    first, inverse = _distinct_rows(np.round(allz / _MERGE_RESOLUTION))
    # number the distinct states in order of first appearance: each candidate's own states
    # are then one run of columns of V (a slice, not a scattered gather, per candidate below)
    by_appearance = np.argsort(first, kind="stable")
    relabel = np.empty_like(by_appearance)
    relabel[by_appearance] = np.arange(by_appearance.size)
    first, inverse = first[by_appearance], relabel[inverse]
    zu = allz[first]
    u = zu.shape[0]

    # Each candidate's distinct states and their multiplicities, in one 1-D unique.
    owner = np.repeat(np.arange(sizes.size), sizes)
    pairs, multiplicity = np.unique(owner * u + inverse, return_counts=True)
    bounds = np.searchsorted(pairs, np.arange(sizes.size + 1) * u)
    groups = [
        (pairs[lo:hi] - a * u, multiplicity[lo:hi])
        for a, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:], strict=True))
    ]
    return zu, groups


def _distinct_rows(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, inverse): index of each distinct row's first occurrence, and each row's group.

    A lexsort on the columns then a run-length split: same result as np.unique(axis=0) but
    several times faster for ~10^4 rows of 8 keys.
    """
    order = np.lexsort(keys.T[::-1])
    srt = keys[order]
    new = np.empty(order.size, dtype=bool)
    new[0] = True
    new[1:] = np.any(srt[1:] != srt[:-1], axis=1)
    group = np.cumsum(new) - 1
    inverse = np.empty(order.size, dtype=np.int64)
    inverse[order] = group
    first = np.full(int(group[-1]) + 1, order.size, dtype=np.int64)
    np.minimum.at(first, group, order)
    return first, inverse


def jittered_cholesky(s: np.ndarray, jitter: tuple[float, ...]) -> np.ndarray:
    """Lower Cholesky factor of a candidate's S_a for the first gp.jitter that works."""
    for j in jitter:
        try:
            return sla.cholesky(
                s + j * np.eye(s.shape[0]) if j else s, lower=True, check_finite=False
            )
        except np.linalg.LinAlgError:
            continue
    raise NumericalError(
        "hypothetical-conditioning covariance is not positive definite even with jitter: "
        "add a larger value to gp.jitter"
    )


def reductions(
    kern: Matern52ARD,
    zg: np.ndarray,
    zu: np.ndarray,
    groups: list[tuple[np.ndarray, np.ndarray]],
    wv: np.ndarray,
    noise: float,
    jitter: tuple[float, ...],
    combine: np.ndarray | None = None,
    cross: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(dvar (A, N_eval), variance at the grid) when the posterior covariance of [G U] is
    K - wv^T wv: the exact GP's wv = L^-1 K(X, [G U]), the sparse one's w = L_R^T phi.
    `cross`: Sigma(U, G) = K(U, G) - V^T W when the caller has made it (the sparse path).

    `combine` (T, N_eval): the targets are the linear functionals C f(G) instead of the grid
    values (a program's derivative bands, cycle/spec_targets.py); everything above is linear
    in the grid's columns, so C applies to W and K(U, G), and the prior variance of C f(G) is
    diag(C K(G, G) C^T). Returns (dvar (A, T), variance of the T functionals)."""
    n_eval, u = zg.shape[0], zu.shape[0]
    w, v = wv[:, :n_eval], wv[:, n_eval:]
    if combine is None:
        prior = kern.diag(zg)
        ct = kern(zu, zg) if cross is None else cross
    else:
        w = w @ combine.T
        prior = np.einsum("ij,jk,ik->i", combine, kern(zg), combine)
        ct = kern(zu, zg) @ combine.T if cross is None else cross @ combine.T
    var_g = np.maximum(prior - np.einsum("ij,ij->j", w, w), 0.0)
    # s(U, G) = K(U, G) - V^T W: prior-minus-explained cross-covariance, one gemm. Rows of ct
    # are states, so a candidate's block is a contiguous row gather.
    if cross is None:
        ct -= v.T @ w
    # Posterior covariance among the distinct states: all of it in one gemm when |U| is small
    # against the candidates' own blocks (the usual case: ~700 distinct of ~9,000 states),
    # else per candidate.
    s_all = None
    if u * u <= 4 * sum(idx.size**2 for idx, _ in groups):
        s_all = kern(zu)
        s_all -= v.T @ v

    dvar = np.empty((len(groups), var_g.size))
    for a, (idx, counts) in enumerate(groups):
        dvar[a] = _candidate_reduction(kern, zu, v, ct, s_all, idx, counts, noise, jitter)
    np.clip(dvar, 0.0, var_g, out=dvar)
    return dvar, var_g


def _candidate_reduction(
    kern: Matern52ARD,
    zu: np.ndarray,
    v: np.ndarray,
    ct: np.ndarray,
    s_all: np.ndarray | None,
    idx: np.ndarray,
    counts: np.ndarray,
    noise: float,
    jitter: tuple[float, ...],
) -> np.ndarray:
    """diag(s_a^T (S_a + sigma_n^2 / counts)^-1 s_a) for one candidate's distinct states idx."""
    if s_all is not None:
        s = s_all[np.ix_(idx, idx)]
    else:
        va = _columns(v, idx)
        s = kern(zu[idx]) - va.T @ va
    s[np.diag_indices_from(s)] += noise / counts
    lc = jittered_cholesky(s, jitter)
    t = lower_solve(lc, ct[idx])  # ct[idx] is a fresh copy: solved in its own memory
    return np.einsum("ij,ij->j", t, t)


def _columns(v: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """v[:, idx] for sorted idx: the runs of consecutive indices as slices (a candidate's own
    states are one run, the states it shares with earlier candidates a few more)."""
    cuts = np.flatnonzero(np.diff(idx) != 1) + 1
    if cuts.size == 0:
        return v[:, idx[0] : idx[-1] + 1]
    if cuts.size > 8:
        return v[:, idx]
    runs = np.split(idx, cuts)
    return np.hstack([v[:, r[0] : r[-1] + 1] for r in runs])
