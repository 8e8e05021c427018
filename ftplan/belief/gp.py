"""Exact GP posterior of Cm over the 8-D state (paper eqs. 1-2; Rasmussen & Williams Alg. 2.1).

Prior: Cm ~ GP(m(x), k(x, x')) with m the Morelli mean and k Matern-5/2 ARD on scaled inputs;
observations y = Cm + eps, eps ~ N(0, sigma_n^2).

Hyperparameters are fitted by belief/fitting.py (gp.optimizer); `fit` builds the posterior
from them, `refit` warm-starts from the current ones, `add_data` conditions with them held.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla

from ftplan.belief.broad import broad_evidence, fitted_kernel
from ftplan.belief.cholesky import cholesky_with_jitter, log_marginal_likelihood, lower_solve
from ftplan.belief.fitting import fit_hyperparameters, fit_subset
from ftplan.belief.kernel import Matern52ARD, broad_arrays, kernel_from_npz
from ftplan.belief.mean import MorelliMean
from ftplan.belief.noise import (
    QbarNoise,
    noise_from_settings,
    trend_residual_variance,
    with_floor,
)
from ftplan.belief.scaling import InputScaling
from ftplan.belief.trend import TrendKernel, TrimTable, trend_from_settings
from ftplan.belief.trendstore import extra_arrays, kernel_from_arrays
from ftplan.belief.warp import MachWarp
from ftplan.belief.wlstrend import TrendMean, gated_wls_mean, predictive_coefficient_variance
from ftplan.core.durability import sync_file
from ftplan.core.errors import FtplanError, NumericalError

if TYPE_CHECKING:
    from ftplan.settings import Settings

NPZ_FORMAT = 1


class BeliefFileError(FtplanError):
    """A stored GP belief file is missing, unreadable or not a ftplan belief."""


class GPBelief:
    """GP posterior over Cm given training states X (n, 8) in STATE_NAMES order and values y.

    `predict(Xs) -> (mean, var)` gives the latent (noise-free) posterior; `add_data` conditions
    on more data with hyperparameters and input scaling unchanged.
    """

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        *,
        kernel: Matern52ARD | TrendKernel,
        mean: MorelliMean | TrendMean,
        noise_variance: float,
        scaling: InputScaling | None = None,
        jitter: tuple[float, ...] = (0.0, 1e-10, 1e-8, 1e-6),
        noise_model: QbarNoise | None = None,
    ) -> None:
        x = np.atleast_2d(np.asarray(x, float))
        y = np.asarray(y, float).ravel()
        if x.shape[0] != y.size or x.shape[0] == 0:
            raise NumericalError(f"GP needs matching, non-empty X and y (got {x.shape}, {y.size})")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise NumericalError("GP training data contain NaN or infinite values")
        self.x = x
        self.y = y
        self.kernel = kernel
        self.mean = mean
        self.noise_variance = float(noise_variance)
        self.noise_model = noise_model  # None: sigma_n^2 everywhere (belief/noise.py)
        self.scaling = scaling if scaling is not None else InputScaling.from_data(x)
        self.jitter = tuple(jitter)
        self.fit_report: dict[str, float | int | bool] = {}  # filled by fit()
        self._factorize()

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_settings(
        cls,
        x: np.ndarray,
        y: np.ndarray,
        settings: Settings,
        length_scales: np.ndarray,
        signal_variance: float,
        scaling: InputScaling | None = None,
        broad_ratio: float = 0.0,
    ) -> GPBelief:
        """Posterior with given (not optimised) hyperparameters and the configured mean/noise;
        broad_ratio: the kernel's kappa at gp.broad_scale (belief/kernel.py)."""
        ls = np.asarray(length_scales, float)
        return cls(
            x,
            y,
            kernel=Matern52ARD(ls, float(signal_variance), broad_ratio, settings.gp.broad_scale),
            mean=morelli_mean_from_settings(settings),
            noise_variance=settings.gp.noise_variance,
            scaling=scaling,
            jitter=settings.gp.jitter,
        )

    @classmethod
    def fit(
        cls,
        x: np.ndarray,
        y: np.ndarray,
        settings: Settings,
        start: GPBelief | None = None,
        trims: TrimTable | None = None,
    ) -> GPBelief:
        """Fit hyperparameters to (X, y) by the configured optimizer (gp.optimizer).

        Without `start` (fit-baseline) the input scaling is fixed here (gp.scaling) and the mean
        chosen (gp.mean); with `start` (a refit after an update) its scaling and mean are kept and
        its hyperparameters are the warm start. gp.trend needs `trims` (each maneuver's trim,
        belief/trend.py) on a cold fit; a refit keeps the start's trend and noise model.
        """
        gp = settings.gp
        x = np.atleast_2d(np.asarray(x, float))
        y = np.asarray(y, float).ravel()
        if start is not None:
            mean, scaling, noise = start.mean, start.scaling, start.noise_model
            trend = start.kernel if isinstance(start.kernel, TrendKernel) else None
        else:
            mean = mean_from_settings(settings, x, y)
            scaling = scaling_from_settings(settings, x)
            noise = noise_from_settings(settings)
            trend = trend_from_settings(settings, trims, scaling, Matern52ARD(np.ones(x.shape[1])))
        cold_wls = start is None and trend is not None and gp.trend_fit == "wls"
        refused: list[str] = []
        if isinstance(mean, TrendMean) or cold_wls:
            # gp.trend_fit: wls: beta-hat by the trend's own least squares into the prior mean,
            # the Matern on the residual (belief/wlstrend.py); the floor is its sigma-hat^2
            basis = mean.trend.basis if isinstance(mean, TrendMean) else trend.basis  # type: ignore[union-attr]
            wls, refused = gated_wls_mean(mean, basis, x, y, noise, gp)
            mean, trend = (wls, None) if wls is not None else (mean, trend)
            if isinstance(mean, TrendMean) and gp.noise_floor_from_trend:
                gp = with_floor(gp, mean.trend.residual_variance)
        keep = fit_subset(x.shape[0], gp.max_fit_points)  # hyperparameters on a stride
        z = scaling.transform(x[keep])
        resid = y[keep] - mean(x[keep])
        scale = None if noise is None else noise.scale(x[keep])
        if trend is not None and gp.noise_floor_from_trend:
            gp = with_floor(gp, trend_residual_variance(trend, z, resid, scale))
        extra = None if trend is None else trend.trend_cov(z)  # the integrated-out trend
        ls, s2, sn2, report = fit_hyperparameters(z, resid, gp, start, extra, scale)
        # the broad part's amplitude, the fine part held (gp.broad, belief/broad.py)
        evidence = broad_evidence(
            z, resid, ls, s2, sn2, gp.broad_scale, gp.jitter, extra=extra, noise_scale=scale
        )
        kernel, report = fitted_kernel(gp, ls, s2, evidence, report)
        belief = cls(
            x,
            y,
            kernel=kernel if trend is None else trend.with_base(kernel),
            mean=mean,
            noise_variance=sn2,
            scaling=scaling,
            jitter=gp.jitter,
            noise_model=noise,
        )
        belief.fit_report = {"log_marginal_likelihood": belief.log_marginal_likelihood(), **report}
        if refused:  # gp.trend_gate: the least-squares trend is not an aircraft's
            belief.fit_report["trend_gate_refused"] = "; ".join(refused)
        return belief

    def refit(self, settings: Settings) -> GPBelief:
        """A new belief on the same data with hyperparameters refitted, warm-started from these."""
        return GPBelief.fit(self.x, self.y, settings, start=self)

    # ------------------------------------------------------------------ posterior

    def _factorize(self) -> None:
        # R&W Alg. 2.1: L = chol(K + sigma_n^2 I), alpha = L^T \ (L \ (y - m)).
        self._z = self.scaling.transform(self.x)
        self._resid = self.y - self.mean(self.x)
        k = self.kernel(self._z)
        k[np.diag_indices_from(k)] += self._noise_excess(self.x)
        self._chol, self.jitter_used = cholesky_with_jitter(k, self.noise_variance, self.jitter)
        self._alpha = sla.cho_solve((self._chol, True), self._resid, check_finite=False)
        self.fresh = True  # the factor is what from_npz would compute from the saved file

    def copy(self) -> GPBelief:
        """A shallow copy: add_data and refit replace arrays, never write into them, so a copy
        can be conditioned further without touching the original."""
        other = object.__new__(GPBelief)
        other.__dict__.update(self.__dict__)
        other.fit_report = dict(self.fit_report)
        return other

    def _noise_excess(self, states: np.ndarray) -> np.ndarray | float:
        """sigma^2(x) - sigma_n^2 per row (0 for constant noise): added to K's diagonal."""
        if self.noise_model is None:
            return 0.0
        return self.noise_variance * (self.noise_model.scale(states) - 1.0)

    def noise_at(self, states: np.ndarray) -> np.ndarray:
        """Observation noise variance at states (m,): sigma_n^2, or its q-bar scaling."""
        xs = np.atleast_2d(np.asarray(states, float))
        return self.noise_variance + self._noise_excess(xs) + np.zeros(xs.shape[0])

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def cholesky(self) -> np.ndarray:
        """Lower factor L of K(X, X) + (sigma_n^2 + jitter) I (read-only use)."""
        return self._chol

    @property
    def train_scaled(self) -> np.ndarray:
        """Training inputs in scaled [0, 1] coordinates."""
        return self._z

    @property
    def observation_variance(self) -> float:
        """sigma_n^2 plus the jitter the factorisation needed: the diagonal added to K."""
        return self.noise_variance + self.jitter_used

    def scaled(self, states: np.ndarray) -> np.ndarray:
        return self.scaling.transform(states)

    def predict(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and latent variance at states (m, 8) (paper eqs. 1-2)."""
        xs = np.atleast_2d(np.asarray(states, float))
        ks = self.kernel(self._z, self.scaled(xs))
        mu = self.mean(xs) + ks.T @ self._alpha
        v = sla.solve_triangular(self._chol, ks, lower=True, check_finite=False)
        var = self.kernel.diag(self.scaled(xs)) - np.einsum("ij,ij->j", v, v)
        return mu, self._with_coefficient_variance(np.maximum(var, 0.0), xs, v)

    def latent_variance(self, states: np.ndarray) -> np.ndarray:
        """predict's variance alone, for maps of many states (the envelope's 2,665): the
        triangular solve in the cross-covariance's own memory (lower_solve), equal to predict's
        to ~1e-15 relative."""
        xs = np.atleast_2d(np.asarray(states, float))
        v = lower_solve(self._chol, self.kernel(self._z, self.scaled(xs)))
        var = np.maximum(self.kernel.diag(self.scaled(xs)) - np.einsum("ij,ij->j", v, v), 0.0)
        return self._with_coefficient_variance(var, xs, v)

    def _with_coefficient_variance(
        self, var: np.ndarray, xs: np.ndarray, v: np.ndarray
    ) -> np.ndarray:
        """var + r^T Cov_beta r of a least-squares trend (gp.trend_fit: wls); var untouched
        otherwise (joint stays bit for bit)."""
        if not isinstance(self.mean, TrendMean):
            return var
        return var + predictive_coefficient_variance(self.mean, self._chol, self.x, xs, v)

    def log_marginal_likelihood(self) -> float:
        return log_marginal_likelihood(self._chol, self._resid)

    def add_data(self, x: np.ndarray, y: np.ndarray) -> GPBelief:
        """Condition on more data (hyperparameters and scaling unchanged); returns self.

        Extends the Cholesky factor by a block (O(n^2 m)) rather than refactorising:
        [[L, 0], [B^T, C]] with B = L \\ K(X, Xn), C = chol(K(Xn, Xn) + s I - B^T B).
        """
        x = np.atleast_2d(np.asarray(x, float))
        y = np.asarray(y, float).ravel()
        if x.shape[0] != y.size or x.shape[1] != self.x.shape[1]:
            raise NumericalError(f"new GP data have shapes {x.shape} and {y.size}: need (m, 8), m")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise NumericalError("new GP data contain NaN or infinite values")
        if x.shape[0] == 0:
            return self
        zn = self.scaled(x)
        b = sla.solve_triangular(
            self._chol, self.kernel(self._z, zn), lower=True, check_finite=False
        )
        schur = self.kernel(zn) - b.T @ b
        schur[np.diag_indices_from(schur)] += self._noise_excess(x)
        self.x = np.vstack([self.x, x])
        self.y = np.concatenate([self.y, y])
        try:
            c = sla.cholesky(schur + self.observation_variance * np.eye(x.shape[0]), lower=True)
        except np.linalg.LinAlgError:
            self._factorize()  # fall back to a full factorisation with jitter escalation
            return self
        n, m = self._chol.shape[0], x.shape[0]
        chol = np.zeros((n + m, n + m))
        chol[:n, :n] = self._chol
        chol[n:, :n] = b.T
        chol[n:, n:] = c
        self._chol = chol
        self.fresh = False  # equal to a fresh factorisation up to rounding, not bit for bit
        self._z = np.vstack([self._z, zn])
        self._resid = np.concatenate([self._resid, y - self.mean(x)])
        self._alpha = sla.cho_solve((self._chol, True), self._resid, check_finite=False)
        return self

    # ------------------------------------------------------------------ storage

    def to_npz(self, path: str | Path) -> None:
        """Write training data, hyperparameters and scaling as a plain NPZ, atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(
                    f,
                    format=np.int64(NPZ_FORMAT),
                    x=self.x,
                    y=self.y,
                    length_scales=self.kernel.length_scales,
                    signal_variance=np.float64(self.kernel.signal_variance),
                    noise_variance=np.float64(self.noise_variance),
                    scale_lower=self.scaling.lower,
                    scale_upper=self.scaling.upper,
                    mean_theta=np.asarray(self.mean.theta, float),
                    mean_chord_ft=np.float64(self.mean.mean_chord_ft),
                    jitter=np.asarray(self.jitter, float),
                    **extra_arrays(self.kernel, self.noise_model, self.mean),
                    **broad_arrays(self.kernel),
                    **warp_arrays(self.scaling),
                )
                f.flush()
                sync_file(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def from_npz(cls, path: str | Path) -> GPBelief:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as d:
                data = {k: d[k] for k in d.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
            raise BeliefFileError(f"{path}: cannot read GP belief ({e})") from None
        need = [
            "format",
            "x",
            "y",
            "length_scales",
            "signal_variance",
            "noise_variance",
            "scale_lower",
            "scale_upper",
            "mean_theta",
            "mean_chord_ft",
            "jitter",
        ]
        missing = [k for k in need if k not in data]
        if missing:
            raise BeliefFileError(f"{path}: not a ftplan GP belief (missing {', '.join(missing)})")
        if int(data["format"]) != NPZ_FORMAT:
            raise BeliefFileError(f"{path}: GP belief format {int(data['format'])} not supported")
        try:
            warp = data.get("mach_warp_floor")  # absent: no warp (files before issue 22)
            warp = None if warp is None else MachWarp(float(warp))
            scaling = InputScaling(data["scale_lower"], data["scale_upper"], warp)
            base = kernel_from_npz(data)
            chord = float(data["mean_chord_ft"])
            kernel, noise, wls = kernel_from_arrays(data, base, scaling, chord)
            mean = MorelliMean(tuple(float(v) for v in data["mean_theta"]), chord)
            return cls(
                data["x"],
                data["y"],
                kernel=kernel,
                mean=mean if wls is None else TrendMean(mean, wls),
                noise_variance=float(data["noise_variance"]),
                scaling=scaling,
                jitter=tuple(float(v) for v in data["jitter"]),
                noise_model=noise,
            )
        except (ValueError, TypeError, IndexError, NumericalError) as e:
            # a hand-edited or mixed-up file: name it (the constructor's own message does not)
            raise BeliefFileError(f"{path}: corrupt GP belief ({e})") from None


def morelli_mean_from_settings(settings: Settings) -> MorelliMean:
    return MorelliMean(settings.mean_coefficients.vector(), settings.aircraft.mean_chord_ft)


def mean_from_settings(settings: Settings, x: np.ndarray, y: np.ndarray) -> MorelliMean:
    """The prior mean: the Morelli model with the configured coefficients, as given."""
    return morelli_mean_from_settings(settings)


def scaling_from_settings(settings: Settings, x: np.ndarray) -> InputScaling:
    """gp.scaling: min-max of the fitting data (paper) or the aircraft's envelope; gp.mach_warp
    on top (belief/warp.py)."""
    env = settings.aircraft.envelope
    if settings.gp.scaling == "envelope" and env is not None:
        scaling = InputScaling.from_envelope(env)
    else:
        scaling = InputScaling.from_data(x)
    if settings.gp.mach_warp == "none":
        return scaling
    return InputScaling(scaling.lower, scaling.upper, MachWarp(settings.gp.mach_warp_floor))


def warp_arrays(scaling: InputScaling) -> dict[str, np.ndarray]:
    w = scaling.mach_warp
    return {} if w is None else {"mach_warp_floor": np.float64(w.floor)}
