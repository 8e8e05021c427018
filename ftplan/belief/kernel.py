"""Matern nu = 5/2 covariance with ARD length scales (paper Sec. IV-C; R&W eq. 4.17).

k(x, x') = s2 (1 + sqrt5 r + 5/3 r^2) exp(-sqrt5 r), r = ||(x - x') / l||. Inputs are the
already-scaled [0, 1] states (see scaling.InputScaling).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

_SQRT5 = float(np.sqrt(5.0))
_BLOCK_ELEMENTS = 32_768  # elementwise passes in blocks of ~256 kB (L2-resident)


@dataclass(frozen=True)
class Matern52ARD:
    length_scales: np.ndarray  # (d,), in scaled input units
    signal_variance: float = 1.0

    def __post_init__(self) -> None:
        ls = np.asarray(self.length_scales, float).ravel()
        if ls.size == 0 or np.any(~np.isfinite(ls)) or np.any(ls <= 0):
            raise ValueError("length scales must be positive and finite")
        object.__setattr__(self, "length_scales", ls)
        if not (np.isfinite(self.signal_variance) and self.signal_variance > 0):
            raise ValueError("signal variance must be positive and finite")

    def _sq_dist(
        self, a: np.ndarray, b: np.ndarray, then: Callable[[np.ndarray], object] | None = None
    ) -> np.ndarray:
        """||a||^2 + ||b||^2 - 2 a.b on length-scaled inputs: one gemm instead of an (n, m, d)
        cube, then the elementwise passes in place per row block that stays in cache (at
        n x m ~ 10^7 memory traffic, not flops, is the cost), each block handed to `then` while
        it is still there. Per element the operations and their order are those of the plain
        expression, so the same bits."""
        a = a / self.length_scales
        b = b / self.length_scales
        d2 = a @ b.T
        an, bn = (a * a).sum(1), (b * b).sum(1)
        rows = max(1, _BLOCK_ELEMENTS // max(1, d2.shape[1]))
        for lo in range(0, d2.shape[0], rows):
            blk = d2[lo : lo + rows]
            blk *= 2.0
            sq = an[lo : lo + rows, None] + bn[None, :]
            sq -= blk
            np.maximum(sq, 0.0, out=blk)
            if then is not None:
                then(blk)
        return d2

    @staticmethod
    def _matern(d2: np.ndarray, s2: float) -> np.ndarray:
        """s2 (1 + r5 + 5/3 d2) exp(-r5), r5 = sqrt(5 d2), computed in place over d2 in row
        blocks that stay in cache (elementwise, so bit-identical to the one-line expression);
        __call__ applies it to each block of _sq_dist while that block is in cache."""
        rows = max(1, _BLOCK_ELEMENTS // max(1, d2.shape[1]))
        for lo in range(0, d2.shape[0], rows):
            blk = d2[lo : lo + rows]
            r5 = np.multiply(blk, 5.0)
            np.sqrt(r5, out=r5)
            e = np.negative(r5)
            np.exp(e, out=e)
            r5 += 1.0
            blk *= 5.0 / 3.0
            r5 += blk
            r5 *= s2
            r5 *= e
            blk[...] = r5
        return d2

    def __call__(self, a: np.ndarray, b: np.ndarray | None = None) -> np.ndarray:
        """Cross-covariance matrix K(a, b), (len(a), len(b)); K(a, a) if b is None."""
        a = np.atleast_2d(np.asarray(a, float))
        bb = a if b is None else np.atleast_2d(np.asarray(b, float))
        s2 = self.signal_variance
        k = self._sq_dist(a, bb, then=lambda blk: self._matern(blk, s2))  # one trip through memory
        if b is None:
            np.fill_diagonal(k, self.signal_variance)  # exact r = 0 on the diagonal
        return k

    def diag(self, a: np.ndarray) -> np.ndarray:
        """k(x, x) for each row: the signal variance (stationary kernel)."""
        return np.full(np.atleast_2d(a).shape[0], self.signal_variance)
