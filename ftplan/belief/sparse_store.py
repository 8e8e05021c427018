"""The sparse belief's sufficient statistics in its gp.npz (belief/sparse.py, belief/kinds.py).

stat_a = beta Phi Phi^T is symmetric bit for bit (Phi Phi^T by one syrk per column block, the
blocks and the streamed updates summed alike), so the file keeps its upper triangle only,
row-major (stat_a_upper, M (M + 1) / 2 values): 4 MB instead of 8 at M = 1,000, in every
plans/NN/gp.npz of a program past the switch, and the same matrix when read back. Files
written before this hold the full stat_a and still load.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

STATS = ("a", "b", "phi2", "rr", "n")  # the sufficient statistics a sparse gp.npz keeps


def stats_arrays(stats: Mapping[str, np.ndarray | float | int]) -> dict[str, np.ndarray]:
    """The arrays to write: stat_a_upper (packed upper triangle) and stat_b ... stat_n."""
    a = np.asarray(stats["a"], float)
    out = {"stat_a_upper": a[np.triu_indices(a.shape[0])]}
    out.update({f"stat_{k}": np.asarray(stats[k]) for k in STATS if k != "a"})
    return out


def stats_from_arrays(data: Mapping[str, np.ndarray], m: int) -> dict[str, np.ndarray]:
    """The statistics back (KeyError naming what is missing); m = the number of inducing inputs."""
    out = {k: data[f"stat_{k}"] for k in STATS if k != "a"}
    if "stat_a_upper" not in data:
        out["a"] = data["stat_a"]  # a file from before the packed form
        return out
    packed = np.asarray(data["stat_a_upper"], float).ravel()
    if packed.size != m * (m + 1) // 2:
        raise ValueError(f"stat_a_upper has {packed.size} values, {m} inducing inputs need "
                         f"{m * (m + 1) // 2}")  # fmt: skip
    a = np.zeros((m, m))
    a[np.triu_indices(m)] = packed
    out["a"] = a + np.triu(a, 1).T  # the lower triangle is the upper's mirror, exactly
    return out
