"""Which belief: the exact GP (belief/gp.py) or the sparse one (belief/sparse.py), by gp.kind
and the switch gp.sparse_above; and the sparse belief's file.

gp.kind: exact  -- the exact GP at every n (the paper).
gp.kind: sparse -- the exact GP while n <= gp.sparse_above (or with gp.trend or q-bar noise,
                   which the sparse belief does not have), the sparse belief beyond: the
                   update that takes n past the switch converts the belief (same data, mean,
                   scaling and hyperparameters; Z chosen; A and b built), and from then on
                   updates stream into A and b and refits use the collapsed bound. Below the
                   switch nothing differs from kind: exact, bit for bit.

The sparse model/gp.npz (kind = "sparse") holds what a reader needs to rebuild the posterior
without the code: the exact GP's keys (x, y, length_scales, signal_variance, noise_variance,
scale_lower/upper, mean_theta, mean_chord_ft, jitter) plus inducing (M, 8) states Z,
inducing_jitter j (Lz = chol(K(Z, Z) + j I)), anchors (the grid rows of Z), and the sufficient
statistics stat_a = beta Phi Phi^T (M, M; its upper triangle stat_a_upper, row-major:
belief/sparse_store.py), stat_b = beta Phi r (M,), stat_phi2, stat_rr,
stat_n (beta = 1 / noise_variance, Phi = Lz^-1 K(Z, X), r = y - m(X), kernel on scaled inputs).
Then A = I + stat_a, mean = m(x*) + phi^T A^-1 stat_b, var = k** - |phi|^2 + phi^T A^-1 phi
with phi = Lz^-1 k(Z, x*). stat_a and stat_b can be rebuilt from x and y (they are, on a refit).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ftplan.belief.gp import BeliefFileError, GPBelief
from ftplan.belief.kernel import Matern52ARD, kernel_from_npz
from ftplan.belief.mean import MorelliMean
from ftplan.belief.scaling import InputScaling
from ftplan.belief.sparse import SparseGPBelief
from ftplan.belief.sparse_store import STATS, stats_from_arrays
from ftplan.belief.warp import MachWarp
from ftplan.core.errors import NumericalError

if TYPE_CHECKING:
    from ftplan.belief.trend import TrimTable
    from ftplan.settings import Settings

Belief = GPBelief | SparseGPBelief


def wants_sparse(settings: Settings, n: int) -> bool:
    """gp.kind sparse past gp.sparse_above, for a belief without gp.trend and with constant
    noise (the sparse belief has neither: with them, e.g. the T-38 import, the GP stays exact)."""
    gp = settings.gp
    plain = gp.trend == "none" and gp.noise_model == "constant"
    return gp.kind == "sparse" and plain and n > gp.sparse_above


def fit_belief(
    x: np.ndarray,
    y: np.ndarray,
    settings: Settings,
    anchors: np.ndarray | None = None,
    trims: TrimTable | None = None,
    start: GPBelief | None = None,
) -> Belief:
    """The fit at fit-baseline of the belief gp.kind asks for at this n (`trims`: the exact
    GP's gp.trend; the sparse belief has none, a settings check). `start`: a program's previous
    sortie, whose scaling, mean and hyperparameters warm-start the fit of either kind (as a
    refit does: no restarts, gp.refit_max_iterations); the inducing inputs are chosen afresh."""
    if wants_sparse(settings, np.atleast_2d(x).shape[0]):
        return SparseGPBelief.fit(x, y, settings, start=start, anchors=anchors)
    return GPBelief.fit(x, y, settings, start=start, trims=trims)


def at_size(belief: Belief, settings: Settings, anchors: np.ndarray | None = None) -> Belief:
    """The belief itself, or (an exact one past gp.sparse_above) its sparse conversion."""
    if isinstance(belief, GPBelief) and wants_sparse(settings, belief.n):
        if not isinstance(belief.kernel, Matern52ARD) or belief.noise_model is not None:
            raise NumericalError("gp.kind: sparse: the belief has a trend or q-bar noise")
        return SparseGPBelief.from_exact(belief, settings, anchors)
    return belief


def belief_from_npz(path: str | Path) -> Belief:
    """model/gp.npz of either kind (a file without `kind` is the exact GP's)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as d:
            kind = str(d["kind"]) if "kind" in d.files else "exact"
            if kind != "sparse":
                return GPBelief.from_npz(path)
            data = {k: d[k] for k in d.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise BeliefFileError(f"{path}: cannot read GP belief ({e})") from None
    need = ["x", "y", "length_scales", "signal_variance", "noise_variance", "scale_lower"]
    need += ["scale_upper", "mean_theta", "mean_chord_ft", "jitter", "inducing"]
    need += ["inducing_jitter", "anchors", *(f"stat_{k}" for k in STATS if k != "a")]
    need += [] if "stat_a_upper" in data else ["stat_a"]
    missing = [k for k in need if k not in data]
    if missing:
        raise BeliefFileError(f"{path}: not a ftplan sparse belief (missing {', '.join(missing)})")
    try:
        return SparseGPBelief(
            data["x"],
            data["y"],
            kernel=kernel_from_npz(data),
            mean=MorelliMean(
                tuple(float(v) for v in data["mean_theta"]), float(data["mean_chord_ft"])
            ),
            noise_variance=float(data["noise_variance"]),
            scaling=InputScaling(data["scale_lower"], data["scale_upper"], _warp_of(data)),
            inducing=data["inducing"],
            anchors=data["anchors"],
            jitter=tuple(float(v) for v in data["jitter"]),
            stats=stats_from_arrays(data, int(np.atleast_2d(data["inducing"]).shape[0])),
            inducing_jitter=float(data["inducing_jitter"]),
        )
    except (ValueError, TypeError, IndexError, KeyError, NumericalError) as e:
        raise BeliefFileError(f"{path}: corrupt sparse GP belief ({e})") from None


def _warp_of(data: dict[str, np.ndarray]) -> MachWarp | None:
    """gp.mach_warp as the file keeps it (absent: no warp), as belief/gp.py reads it."""
    floor = data.get("mach_warp_floor")
    return None if floor is None else MachWarp(float(floor))
