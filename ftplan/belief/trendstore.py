"""The trend kernel term, a least-squares trend and the q-bar noise model in a belief NPZ, as
optional arrays: a file without them is a plain Matern belief with constant noise (files
written before issue 22 load unchanged). A least-squares trend (gp.trend_fit: wls,
belief/wlstrend.py) keeps the same trend_* basis arrays with trend_wls_* (beta-hat, Cov_beta,
sigma-hat^2) and no kernel term."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.noise import QbarNoise
from ftplan.belief.scaling import InputScaling
from ftplan.belief.trend import TrendBasis, TrendKernel, TrimTable
from ftplan.belief.wlstrend import TrendMean, WlsTrend


def _basis_arrays(b: TrendBasis) -> dict[str, object]:
    return {
        "trend_trims": b.trims.table,
        "trend_mach_terms": np.int64(b.mach_terms),
        "trend_mach_ref": np.float64(b.mach_ref),
        "trend_quasi_static": np.int64(b.quasi_static),
        "trend_mach_increment": np.int64(b.mach_increment),
    }


def extra_arrays(
    kernel: Matern52ARD | TrendKernel, noise: QbarNoise | None, mean: object = None
) -> dict[str, object]:
    out: dict[str, object] = {}
    if isinstance(kernel, TrendKernel):
        basis = _basis_arrays(kernel.basis)  # the key order of files written before
        out.update(trend_trims=basis.pop("trend_trims"), trend_prior_sd=kernel.prior_sd, **basis)
    if isinstance(mean, TrendMean):
        t = mean.trend
        out.update(
            _basis_arrays(t.basis),
            trend_wls_coef=t.coef,
            trend_wls_cov=t.cov,
            trend_wls_sigma2=np.float64(t.residual_variance),
        )
    if noise is not None:
        out["noise_qbar_ref_psf"] = np.float64(noise.qbar_ref_psf)
    return out


def _flag(data: Mapping[str, np.ndarray], key: str) -> bool:
    return key in data and bool(int(data[key]))  # absent in files written before it


def kernel_from_arrays(
    data: Mapping[str, np.ndarray], base: Matern52ARD, scaling: InputScaling, chord_ft: float
) -> tuple[Matern52ARD | TrendKernel, QbarNoise | None, WlsTrend | None]:
    """(kernel, noise model, least-squares trend or None) of a stored belief."""
    noise = None
    if "noise_qbar_ref_psf" in data:
        noise = QbarNoise(float(data["noise_qbar_ref_psf"]))
    if "trend_trims" not in data:
        return base, noise, None
    basis = TrendBasis(
        TrimTable(data["trend_trims"]),
        chord_ft,
        mach_terms=bool(int(data["trend_mach_terms"])),
        mach_ref=float(data["trend_mach_ref"]),
        quasi_static=_flag(data, "trend_quasi_static"),
        mach_increment=_flag(data, "trend_mach_increment"),
    )
    if "trend_wls_coef" in data:
        wls = WlsTrend(
            basis, data["trend_wls_coef"], data["trend_wls_cov"], float(data["trend_wls_sigma2"])
        )
        return base, noise, wls
    return TrendKernel(base, basis, data["trend_prior_sd"], scaling), noise, None
