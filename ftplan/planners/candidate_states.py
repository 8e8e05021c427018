"""The candidates' states as the wIVR sees them (exact and sparse alike): the union U of their
distinct scaled states, each candidate's rows of U with multiplicities (k noisy copies of one
state condition the GP like one observation with noise sigma_n^2 / k), and the jittered Cholesky
of a candidate's hypothetical-conditioning covariance."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ftplan.core.errors import NumericalError

if TYPE_CHECKING:
    from ftplan.belief.gp import GPBelief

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
