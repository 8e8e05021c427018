"""Sparse GP posterior of Cm (gp.kind: sparse): the collapsed variational posterior of Titsias
(2009) (SGPR / VFE) with M inducing inputs Z, for test programs of 10^4-10^5 samples.

With Kuu = K(Z, Z) + j I = Lz Lz^T, Phi_X = Lz^-1 K(Z, X), beta = 1 / sigma_n^2, the posterior
is carried by the sufficient statistics

    A = I + beta Phi_X Phi_X^T = La La^T,   b = beta Phi_X (y - m(X))      (M x M, M)

and at a state x* with phi = Lz^-1 k(Z, x*), psi = La^-1 phi:

    mean = m(x*) + phi^T A^-1 b,   var = k(x*, x*) - |phi|^2 + |psi|^2       (latent)

(Titsias 2009 eq. 6 in whitened coordinates u = Lz v, q(v) = N(A^-1 b, A^-1)). With Z = X this
is the exact posterior. New data add beta Phi_n Phi_n^T and beta Phi_n r_n to A and b: an
update is O(n_new M^2 + M^3) and exact given Z and the hyperparameters; a refit (new
hyperparameters, Z chosen again) rebuilds A and b from the stored data in O(n M^2).

Z: the anchors (the cycle passes the evaluation grid, where wIVR measures the variance), then
greedy picks from the data until M (gp.inducing_points, anchors included): the sample whose
prior variance the points so far explain least (pivoted Cholesky on the current hyperparameters,
belief/sparse_inducing.py). Z is chosen at the switch and at each refit.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla
from scipy.linalg import blas, lapack

from ftplan.belief.broad import broad_evidence, fitted_kernel
from ftplan.belief.cholesky import cholesky_with_jitter, lower_solve
from ftplan.belief.fitting import fit_hyperparameters, fit_subset
from ftplan.belief.gp import NPZ_FORMAT, warp_arrays
from ftplan.belief.kernel import Matern52ARD, broad_arrays
from ftplan.belief.mean import MorelliMean
from ftplan.belief.scaling import InputScaling
from ftplan.belief.sparse_bound import collapsed_bound_and_grad, inducing_cholesky
from ftplan.belief.sparse_inducing import (
    DEFAULT_JITTER,
    choose_inducing,
    greedy_variance_inducing,
)
from ftplan.belief.sparse_store import stats_arrays
from ftplan.core.errors import NumericalError
from ftplan.core.fileio import atomic_write_npz_uncompressed
from ftplan.core.threads import one_blas_thread

if TYPE_CHECKING:
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import Settings

_COLUMNS = 4096  # data or test columns per block: (M, 4096) doubles = 32 MB at M = 1,000


BROAD_JITTER_FLOOR = 1e-8  # relative jitter of K(Z, Z) under the broad kernel part (_build)


class SparseGPBelief:
    """The SGPR posterior over Cm given training states X (n, 8), values y and inducing states Z
    (M, 8), all in STATE_NAMES order; the interface of GPBelief where the cycle, the planners
    and the metrics use it (predict, latent_variance, add_data, refit, to_npz, copy)."""

    kind = "sparse"
    noise_model = None  # constant sigma_n^2 (gp.noise_model: constant, settings check)

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        *,
        kernel: Matern52ARD,
        mean: MorelliMean,
        noise_variance: float,
        scaling: InputScaling,
        inducing: np.ndarray,
        anchors: np.ndarray | None = None,
        jitter: tuple[float, ...] = DEFAULT_JITTER,
        stats: dict[str, np.ndarray] | None = None,
        inducing_jitter: float | None = None,
    ) -> None:
        x = np.atleast_2d(np.asarray(x, float))
        y = np.asarray(y, float).ravel()
        if x.shape[0] != y.size or x.shape[0] == 0:
            raise NumericalError(f"GP needs matching, non-empty X and y (got {x.shape}, {y.size})")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise NumericalError("GP training data contain NaN or infinite values")
        inducing = np.atleast_2d(np.asarray(inducing, float))
        if inducing.shape[1] != x.shape[1] or not np.all(np.isfinite(inducing)):
            raise NumericalError(f"inducing states must be finite (M, {x.shape[1]})")
        self.x, self.y = x, y
        self.kernel, self.mean, self.scaling = kernel, mean, scaling
        self.noise_variance = float(noise_variance)
        self.inducing = inducing
        self.anchors = np.zeros((0, x.shape[1])) if anchors is None else np.atleast_2d(anchors)
        self.jitter = tuple(jitter)
        self.fit_report: dict[str, float | int | bool] = {}
        with one_blas_thread():  # M^3 and M^2 n work: steadier on the busy 2-core machine
            self._build(stats, inducing_jitter)
        self.fresh = True  # the file stores A and b: loading it factorises the same matrices

    def _build(self, stats: dict[str, np.ndarray] | None, inducing_jitter: float | None) -> None:
        x, kernel, inducing = self.x, self.kernel, self.inducing
        self._zu = self.scaling.transform(inducing)
        kuu = kernel(self._zu)
        s2, jitter = kernel.signal_variance, self.jitter
        if kernel.broad_ratio > 0:
            # the broad part is smooth: K(Z, Z) is then near singular (cond ~1e15 at M = 1,000
            # in a program, R = I - A^-1 indefinite by 3e-10), so a floor under the jitter,
            # relative to k(x, x)
            s2 = kernel.prior_variance
            jitter = tuple(j for j in jitter if j >= BROAD_JITTER_FLOOR) or (BROAD_JITTER_FLOOR,)
        if inducing_jitter is None:
            try:
                self._lz, self.jitter_used = inducing_cholesky(kuu, jitter, s2)
            except np.linalg.LinAlgError:
                raise NumericalError(
                    f"K(Z, Z) ({inducing.shape[0]} inducing points) is not positive definite "
                    "even with jitter: add a larger value to gp.jitter"
                ) from None
        else:  # a stored belief: the jitter it was built with, so the same factor
            self.jitter_used = float(inducing_jitter)
            eye = np.eye(kuu.shape[0])
            self._lz = sla.cholesky(kuu + self.jitter_used * eye, lower=True, check_finite=False)
        if stats is None:
            stats = self._statistics(x, self.y)
        elif int(stats["n"]) != x.shape[0]:
            raise NumericalError(f"statistics hold {int(stats['n'])} points, the data {x.shape[0]}")
        elif np.shape(stats["a"]) != kuu.shape or np.shape(stats["b"]) != kuu.shape[:1]:
            raise NumericalError(f"statistics do not match {kuu.shape[0]} inducing points")
        self._stats = {k: np.array(v, float) for k, v in stats.items()}
        self._lz_inv: np.ndarray | None = None  # Lz^-1, made when first needed; Z's alone,
        # so it outlives the streaming updates (covariance_map)
        self._factorize()

    # ------------------------------------------------------------------ construction

    @classmethod
    def fit(
        cls,
        x: np.ndarray,
        y: np.ndarray,
        settings: Settings,
        start: GPBelief | SparseGPBelief | None = None,
        anchors: np.ndarray | None = None,
    ) -> SparseGPBelief:
        """The hyperparameters by the collapsed bound (MAP with the configured priors, L-BFGS-B,
        analytic gradients; warm-started from `start` as the exact path is) on gp.max_fit_points
        of the data (all of them when 0), then Z chosen on them (module doc) and A and b built
        from all of the data."""
        from ftplan.belief.gp import mean_from_settings, scaling_from_settings

        gp = settings.gp
        x = np.atleast_2d(np.asarray(x, float))
        y = np.asarray(y, float).ravel()
        if start is not None:
            mean, scaling = start.mean, start.scaling
            ls0 = start.kernel.length_scales
            if anchors is None:
                anchors = getattr(start, "anchors", None)
        else:
            mean = mean_from_settings(settings, x, y)
            scaling = scaling_from_settings(settings, x)
            ls0 = np.full(x.shape[1], gp.initial_length_scale)
        anchors = np.zeros((0, x.shape[1])) if anchors is None else np.atleast_2d(anchors)
        keep = fit_subset(x.shape[0], gp.max_fit_points)
        zf = scaling.transform(x[keep])
        resid = y[keep] - mean(x[keep])
        # the bound's own Z: farthest-point picks among the fitting points, at most M of them
        # (the grid anchors carry no data); with gp.max_fit_points <= M that is every fitting
        # point, and the bound is the subset's exact evidence (the exact path's fit)
        z_fit = zf[choose_inducing(zf, zf[:0], min(gp.inducing_points, zf.shape[0]), ls0)]
        evidence = functools.partial(collapsed_bound_and_grad, inducing=z_fit)
        ls, s2, sn2, report = fit_hyperparameters(zf, resid, gp, start, evidence=evidence)
        # the broad part's amplitude, the fine part held (gp.broad, belief/broad.py)
        bound = broad_evidence(zf, resid, ls, s2, sn2, gp.broad_scale, gp.jitter, inducing=z_fit)
        kernel, report = fitted_kernel(gp, ls, s2, bound, report)
        inducing = cls._inducing(x, anchors, scaling, gp.inducing_points, kernel)  # on the new
        belief = cls(
            x, y, kernel=kernel, mean=mean, noise_variance=sn2, scaling=scaling,
            inducing=inducing, anchors=anchors, jitter=gp.jitter,
        )  # fmt: skip
        belief.fit_report = {
            "log_marginal_likelihood": belief.log_marginal_likelihood(),
            **report,
            "inducing_points": int(inducing.shape[0]),
        }
        return belief

    @classmethod
    def from_exact(
        cls, belief: GPBelief, settings: Settings, anchors: np.ndarray | None = None
    ) -> SparseGPBelief:
        """The switch (gp.sparse_above): the exact belief's data, mean, scaling and
        hyperparameters, Z chosen on its length scales, A and b built; nothing refitted."""
        a = np.zeros((0, belief.x.shape[1])) if anchors is None else np.atleast_2d(anchors)
        m = settings.gp.inducing_points
        inducing = cls._inducing(belief.x, a, belief.scaling, m, belief.kernel)
        return cls(
            belief.x, belief.y, kernel=belief.kernel, mean=belief.mean,
            noise_variance=belief.noise_variance, scaling=belief.scaling, inducing=inducing,
            anchors=a, jitter=belief.jitter,
        )  # fmt: skip

    @staticmethod
    def _inducing(
        x: np.ndarray, anchors: np.ndarray, scaling: InputScaling, m: int, kernel: Matern52ARD
    ) -> np.ndarray:
        """Z: the anchors, then greedy-variance picks from the data on `kernel`."""
        za = scaling.transform(anchors[:m])
        with one_blas_thread():
            picks = greedy_variance_inducing(scaling.transform(x), za, m, kernel)
        return np.vstack([anchors[:m], x[picks]])

    def refit(self, settings: Settings) -> SparseGPBelief:
        """Hyperparameters refitted by the bound, warm-started, Z chosen again, A and b rebuilt."""
        return SparseGPBelief.fit(self.x, self.y, settings, start=self, anchors=self.anchors)

    # ------------------------------------------------------------------ statistics

    def phi(self, zs: np.ndarray) -> np.ndarray:
        """Lz^-1 K(Z, zs) (M, len(zs)), the triangular solve in the kernel block's memory."""
        return lower_solve(self._lz, self.kernel(self._zu, zs))

    def _statistics(self, x: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
        """beta Phi Phi^T, beta Phi r, ||Phi||_F^2, |r|^2 and n of (x, y), in column blocks."""
        m = self._zu.shape[0]
        beta = 1.0 / self.noise_variance
        ppt, pr, phi2, rr = np.zeros((m, m)), np.zeros(m), 0.0, 0.0
        for lo in range(0, x.shape[0], _COLUMNS):
            xs = x[lo : lo + _COLUMNS]
            r = y[lo : lo + _COLUMNS] - self.mean(xs)
            phi = self.phi(self.scaled(xs))
            ppt += phi @ phi.T
            pr += phi @ r
            phi2 += float(np.einsum("ij,ij->", phi, phi))
            rr += float(r @ r)
        return {"a": beta * ppt, "b": beta * pr, "phi2": phi2, "rr": rr, "n": x.shape[0]}

    def _factorize(self) -> None:
        m = self._zu.shape[0]
        a = self._stats["a"] + np.eye(m)  # A = I + beta Phi Phi^T
        try:
            self._la = sla.cholesky(a, lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            raise NumericalError("sparse GP: A is not positive definite (check the data)") from None
        self._aw = sla.cho_solve((self._la, True), self._stats["b"], check_finite=False)
        # mean weights on K(Z, x*): Lz^-T A^-1 b
        self._alpha = sla.solve_triangular(self._lz, self._aw, lower=True, trans="T")
        self._rfac: np.ndarray | None = None  # reduction_factor, made when first needed
        self._cmap: np.ndarray | None = None  # covariance_map, made when first needed

    def _reduction_lower(self) -> np.ndarray:
        """R = I - A^-1 in the lower triangle (the upper one is not R's): the posterior
        covariance is Sigma(p, q) = k(p, q) - phi_p^T R phi_q (phi = Lz^-1 k(Z, .)). R's
        eigenvalues lie in [0, 1), so it adds no ill-conditioning to phi's; the form
        Kuu^-1 - B^-1 (one gemm with K(Z, .) and no solve) does, and made S_a indefinite with
        sigma_n^2 at its 1e-6 floor. Its lower triangle is all that potrf (lower) and eigh
        (UPLO L) read."""
        r, info = lapack.dpotri(self._la, lower=1)
        if info != 0:
            raise NumericalError("sparse GP: A^-1 from its Cholesky factor failed")
        np.negative(r, out=r)
        r[np.diag_indices_from(r)] += 1.0
        return r

    def reduction_factor(self) -> np.ndarray:
        """Lower L with L L^T = R (+ a jitter of at most 1e-10: R is only semi-definite where
        no data are), so phi_p^T R phi_q = w_p^T w_q with w = L^T phi: one triangular multiply
        instead of a gemm with R, and every covariance the wIVR forms a Gram matrix."""
        if self._rfac is None:
            r = self._reduction_lower()
            try:
                self._rfac = cholesky_with_jitter(r, 0.0, (0.0, 1e-12, 1e-10))[0]
            except NumericalError:
                # R is semi-definite in exact arithmetic; with a large A (a long program under
                # the broad kernel part: ||A|| ~ 5e8) rounding leaves eigenvalues of ~ -1e-10:
                # clip them at their exact value, 0, and factor that
                mu, v = np.linalg.eigh(r)
                r = (v * np.maximum(mu, 0.0)) @ v.T
                self._rfac = cholesky_with_jitter(r, 0.0, (1e-12, 1e-10, 1e-8))[0]
        return self._rfac

    # ------------------------------------------------------------------ posterior

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def m(self) -> int:
        return self._zu.shape[0]

    @property
    def inducing_scaled(self) -> np.ndarray:
        return self._zu

    @property
    def observation_variance(self) -> float:
        return self.noise_variance

    def noise_at(self, states: np.ndarray) -> np.ndarray:
        """Observation noise variance at states (m,): sigma_n^2 everywhere."""
        return np.full(np.atleast_2d(states).shape[0], self.noise_variance)

    def scaled(self, states: np.ndarray) -> np.ndarray:
        return self.scaling.transform(states)

    def covariance_map(self) -> np.ndarray:
        """B = L_R^T Lz^-1 (M, M), so Sigma(p, q) = k(p, q) - w_p^T w_q with w = B K(Z, .)
        (wIVR, planners/sparse_wivr.py): one gemm per state instead of a triangular solve and
        a triangular multiply, and numpy's gemm releases the GIL, so the plan's one large step
        runs on both cores. Made once per belief (~M^3). Against the triangular pair it moves
        w by ~1e-12 of its norm (an explicit inverse of Lz, cond ~3e5 on a program's belief
        under the broad part: posterior variances within 2e-13)."""
        if self._cmap is None:
            if self._lz_inv is None:
                lz_inv, info = lapack.dtrtri(self._lz, lower=1)
                if info != 0:
                    raise NumericalError("sparse GP: the inducing Cholesky factor is singular")
                self._lz_inv = np.tril(lz_inv)
            self._cmap = blas.dtrmm(1.0, self.reduction_factor(), self._lz_inv, lower=1,
                                    trans_a=1)  # fmt: skip
        return self._cmap

    def predict(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and latent variance at states (m, 8) (module doc)."""
        xs = np.atleast_2d(np.asarray(states, float))
        mu = np.empty(xs.shape[0])
        var = np.empty(xs.shape[0])
        for lo in range(0, xs.shape[0], _COLUMNS):
            blk = xs[lo : lo + _COLUMNS]
            ks = self.kernel(self._zu, self.scaled(blk))
            mu[lo : lo + _COLUMNS] = self.mean(blk) + ks.T @ self._alpha
            phi = lower_solve(self._lz, ks)
            explained = np.einsum("ij,ij->j", phi, phi)
            psi = lower_solve(self._la, phi)
            var[lo : lo + _COLUMNS] = self.kernel.diag(blk) - explained
            var[lo : lo + _COLUMNS] += np.einsum("ij,ij->j", psi, psi)
        return mu, np.maximum(var, 0.0)

    def latent_variance(self, states: np.ndarray) -> np.ndarray:
        return self.predict(states)[1]

    def log_marginal_likelihood(self) -> float:
        """The collapsed bound F on all the data (belief/sparse_bound.py), <= log p(y)."""
        s = self._stats
        n, beta = int(s["n"]), 1.0 / self.noise_variance
        return float(
            -0.5 * n * np.log(2.0 * np.pi)
            + 0.5 * n * np.log(beta)
            - np.log(np.diag(self._la)).sum()
            - 0.5 * beta * float(s["rr"])
            + 0.5 * float(s["b"] @ self._aw)
            - 0.5 * beta * (n * self.kernel.prior_variance - float(s["phi2"]))
        )

    def add_data(self, x: np.ndarray, y: np.ndarray) -> SparseGPBelief:
        """Condition on more data, Z and hyperparameters held: A += beta Phi_n Phi_n^T,
        b += beta Phi_n r_n (exact, O(n_new M^2 + M^3)); returns self."""
        x = np.atleast_2d(np.asarray(x, float))
        y = np.asarray(y, float).ravel()
        if x.shape[0] != y.size or x.shape[1] != self.x.shape[1]:
            raise NumericalError(f"new GP data have shapes {x.shape} and {y.size}: need (m, 8), m")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise NumericalError("new GP data contain NaN or infinite values")
        if x.shape[0] == 0:
            return self
        with one_blas_thread():
            new = self._statistics(x, y)
            self._stats = {k: self._stats[k] + new[k] for k in self._stats}
            self.x = np.vstack([self.x, x])
            self.y = np.concatenate([self.y, y])
            self._factorize()
        return self

    def to_npz(self, path: str | Path) -> None:
        """model/gp.npz of kind sparse (belief/kinds.py says what it holds), atomically."""
        s = self._stats
        atomic_write_npz_uncompressed(
            Path(path), format=np.int64(NPZ_FORMAT), kind=np.array("sparse"), x=self.x,
            y=self.y, length_scales=self.kernel.length_scales,
            signal_variance=np.float64(self.kernel.signal_variance),
            noise_variance=np.float64(self.noise_variance), scale_lower=self.scaling.lower,
            scale_upper=self.scaling.upper, mean_theta=np.asarray(self.mean.theta, float),
            mean_chord_ft=np.float64(self.mean.mean_chord_ft),
            jitter=np.asarray(self.jitter, float), inducing=self.inducing,
            inducing_jitter=np.float64(self.jitter_used), anchors=self.anchors,
            **stats_arrays(s), **warp_arrays(self.scaling), **broad_arrays(self.kernel),
        )  # fmt: skip

    def copy(self) -> SparseGPBelief:
        """A shallow copy (add_data replaces arrays, never writes into them)."""
        other = object.__new__(SparseGPBelief)
        other.__dict__.update(self.__dict__)
        other._stats = dict(self._stats)
        other.fit_report = dict(self.fit_report)
        return other

    def posterior_gradient(
        self, states: np.ndarray, idx: list[int]
    ) -> tuple[np.ndarray, np.ndarray]:
        """dCm/dx_d posterior (mean, latent variance), (m, len(idx)), physical units: the
        derivative GP (belief/derivatives.py) with K(X, .) replaced by the inducing features."""
        from ftplan.belief.derivatives import mean_gradient

        xs = np.atleast_2d(np.asarray(states, float))
        kern, ls = self.kernel, self.kernel.length_scales
        span = self.scaling.span[idx]
        prior = kern.slope_prior / ls[idx] ** 2
        mean = mean_gradient(self.mean, xs)[:, idx]
        var = np.empty_like(mean)
        for lo in range(0, xs.shape[0], 256):
            zs = self.scaled(xs[lo : lo + 256])
            diff = zs[None, :, :] - self._zu[:, None, :]  # (M, b, D)
            r = np.sqrt(np.einsum("nmd,nmd->nm", diff / ls, diff / ls))
            g = kern.slope(r)  # with the broad part (belief/kernel.py)
            for j, d in enumerate(idx):
                b = g * diff[:, :, d] / ls[d] ** 2  # d k(z*, Z) / d z*_d  (M, b)
                mean[lo : lo + 256, j] += (b.T @ self._alpha) / span[j]
                phi = lower_solve(self._lz, np.ascontiguousarray(b))
                explained = np.einsum("ij,ij->j", phi, phi)
                psi = lower_solve(self._la, phi)
                v = prior[j] - explained + np.einsum("ij,ij->j", psi, psi)
                var[lo : lo + 256, j] = np.maximum(v, 0.0) / span[j] ** 2
        return mean, var
