"""Matern nu = 5/2 covariance with ARD length scales (paper Sec. IV-C; R&W eq. 4.17).

k(x, x') = s2 (1 + sqrt5 r + 5/3 r^2) exp(-sqrt5 r), r = ||(x - x') / l||. Inputs are the
already-scaled [0, 1] states (see scaling.InputScaling).

With a broad part (kappa = broad_ratio > 0, rho = broad_scale; gp.broad, issue 22) the
covariance is that plus kappa times the same Matern with every length scale rho times as long:

    k(x, x') = s2 [m(r) + kappa m(r / rho)],  m(r) = (1 + sqrt5 r + 5/3 r^2) exp(-sqrt5 r).

The broad part is a smooth, large-amplitude correction to the prior mean (the A-7 Morelli
model is not the F-16's), its uncertainty integrated out like a trend's: where the flights have
not been, sigma grows with the distance at both scales, not only at the fine one. rho is
configured; kappa is fitted after the other hyperparameters, with them held (belief/broad.py).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

_SQRT5 = float(np.sqrt(5.0))
_BLOCK_ELEMENTS = 32_768  # elementwise passes in blocks of ~256 kB (L2-resident)


def broad_terms(
    r5: np.ndarray, s2: float, kappa: float, rho: float
) -> tuple[np.ndarray, np.ndarray]:
    """The broad part at r5 = sqrt5 r, for the evidence and the bound (belief/hyper.py,
    belief/sparse_bound.py): (s2 kappa m(r / rho), its share s2 (5/3) kappa / rho^2 (1 + sqrt5
    r / rho) e^(-sqrt5 r / rho) of E, where dK / d log l_d = E (dz_d / l_d)^2)."""
    rb = r5 * (1.0 / rho)
    eb = np.exp(-rb)
    kb = (1.0 + rb + rb * rb / 3.0) * eb
    kb *= kappa * s2
    gb = (1.0 + rb) * eb
    gb *= s2 * (5.0 / 3.0) * kappa / rho**2
    return kb, gb


@dataclass(frozen=True)
class Matern52ARD:
    length_scales: np.ndarray  # (d,), in scaled input units
    signal_variance: float = 1.0
    broad_ratio: float = 0.0  # kappa: the broad part's variance over s2 (0: none, the paper)
    broad_scale: float = 5.0  # rho: its length scales over the fine ones

    def __post_init__(self) -> None:
        ls = np.asarray(self.length_scales, float).ravel()
        if ls.size == 0 or np.any(~np.isfinite(ls)) or np.any(ls <= 0):
            raise ValueError("length scales must be positive and finite")
        object.__setattr__(self, "length_scales", ls)
        if not (np.isfinite(self.signal_variance) and self.signal_variance > 0):
            raise ValueError("signal variance must be positive and finite")
        if not (np.isfinite(self.broad_ratio) and self.broad_ratio >= 0):
            raise ValueError("broad ratio must be finite and >= 0")
        if not (np.isfinite(self.broad_scale) and self.broad_scale > 0):
            raise ValueError("broad scale must be positive and finite")

    @property
    def prior_variance(self) -> float:
        """k(x, x): s2 (1 + kappa)."""
        return self.signal_variance * (1.0 + self.broad_ratio)

    def slope(self, r: np.ndarray) -> np.ndarray:
        """g(r) with d k(z, z') / d z_d = g(r) (z_d - z'_d) / l_d^2 (a new array):
        -(5/3) s2 [(1 + sqrt5 r) e^-sqrt5 r + kappa / rho^2 (1 + sqrt5 r / rho) e^-sqrt5 r/rho];
        -g(r) (dz_d / l_d)^2 is dk / d log l_d (belief/hyper.py)."""
        g = (1.0 + _SQRT5 * r) * np.exp(-_SQRT5 * r)
        if self.broad_ratio > 0:
            rb = r / self.broad_scale
            g += (
                (self.broad_ratio / self.broad_scale**2)
                * (1.0 + _SQRT5 * rb)
                * np.exp(-_SQRT5 * rb)
            )
        g *= -(5.0 / 3.0) * self.signal_variance
        return g

    @property
    def slope_prior(self) -> float:
        """-g(0) = (5/3) s2 (1 + kappa / rho^2): the prior variance of dk/dz_d is this / l_d^2."""
        return (5.0 / 3.0) * self.signal_variance * (1.0 + self.broad_ratio / self.broad_scale**2)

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
        if self.broad_ratio > 0:
            k = self._sq_dist(a, bb, then=self._two_scale)
        else:
            k = self._sq_dist(a, bb, then=lambda blk: self._matern(blk, s2))  # one memory trip
        if b is None:
            np.fill_diagonal(k, self.prior_variance)  # exact r = 0 on the diagonal
        return k

    def _two_scale(self, blk: np.ndarray) -> None:
        """s2 [m(r) + kappa m(r / rho)] in place over one block of squared distances: one sqrt
        shared by both parts, the rest in two scratch arrays (the block stays in cache). For a
        whole rho (the profile's 5) e^-sqrt5 r = (e^-sqrt5 r/rho)^rho by multiplication: one
        exp per entry, not two (numpy's float64 exp is scalar libm without AVX-512: 6 ns an
        entry, a multiply 1 ns), within ~1e-15 relative of the second exp."""
        r5 = np.multiply(blk, 5.0)
        np.sqrt(r5, out=r5)  # sqrt5 r
        rb = np.multiply(r5, 1.0 / self.broad_scale)  # sqrt5 r / rho
        e = np.negative(rb)
        np.exp(e, out=e)
        broad = np.multiply(rb, rb, out=blk)  # blk's d2 = (r5)^2 / 5: not needed again
        broad *= 1.0 / 3.0
        broad += rb
        broad += 1.0
        broad *= e  # m(r / rho) in blk
        power = _whole_power(self.broad_scale)
        if power:
            np.multiply(e, e, out=rb)
            for _ in range(power - 2):
                rb *= e
        else:
            np.negative(r5, out=rb)
            np.exp(rb, out=rb)
        np.multiply(r5, r5, out=e)  # rb holds e^-sqrt5 r
        e *= 1.0 / 3.0  # 5/3 d2 = (sqrt5 r)^2 / 3
        e += r5
        e += 1.0
        e *= rb  # m(r)
        broad *= self.broad_ratio
        broad += e
        broad *= self.signal_variance

    def diag(self, a: np.ndarray) -> np.ndarray:
        """k(x, x) for each row: s2 (1 + kappa) (stationary kernel)."""
        return np.full(np.atleast_2d(a).shape[0], self.prior_variance)


def _whole_power(scale: float) -> int:
    """rho as the power for _two_scale's multiplications (2-8), 0 for any other rho."""
    return int(scale) if float(scale).is_integer() and 2 <= scale <= 8 else 0


def broad_arrays(kernel: object) -> dict[str, np.ndarray]:
    """gp.npz's record of the broad part (none when off: such files read as before)."""
    base = getattr(kernel, "base", kernel)  # a TrendKernel's Matern (belief/trend.py)
    ratio = float(getattr(base, "broad_ratio", 0.0))
    if ratio <= 0:
        return {}
    return {"broad_ratio": np.float64(ratio), "broad_scale": np.float64(base.broad_scale)}


def kernel_from_npz(data: Mapping[str, np.ndarray]) -> Matern52ARD:
    """The Matern of a gp.npz (either kind); no broad_* keys: none (files before issue 22's)."""
    plain = Matern52ARD(data["length_scales"], float(data["signal_variance"]))
    if "broad_ratio" not in data:
        return plain
    return dataclasses.replace(
        plain, broad_ratio=float(data["broad_ratio"]), broad_scale=float(data["broad_scale"])
    )
