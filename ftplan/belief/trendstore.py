"""The trend kernel term and the q-bar noise model in a belief NPZ, as optional arrays: a
file without them is a plain Matern belief with constant noise (files written before
issue 22 load unchanged)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.noise import QbarNoise
from ftplan.belief.scaling import InputScaling
from ftplan.belief.trend import TrendBasis, TrendKernel, TrimTable


def extra_arrays(kernel: Matern52ARD | TrendKernel, noise: QbarNoise | None) -> dict[str, object]:
    out: dict[str, object] = {}
    if isinstance(kernel, TrendKernel):
        b = kernel.basis
        out.update(
            trend_trims=b.trims.table,
            trend_prior_sd=kernel.prior_sd,
            trend_mach_terms=np.int64(b.mach_terms),
            trend_mach_ref=np.float64(b.mach_ref),
            trend_quasi_static=np.int64(b.quasi_static),
            trend_mach_increment=np.int64(b.mach_increment),
        )
    if noise is not None:
        out["noise_qbar_ref_psf"] = np.float64(noise.qbar_ref_psf)
    return out


def _flag(data: Mapping[str, np.ndarray], key: str) -> bool:
    return key in data and bool(int(data[key]))  # absent in files written before it


def kernel_from_arrays(
    data: Mapping[str, np.ndarray], base: Matern52ARD, scaling: InputScaling, chord_ft: float
) -> tuple[Matern52ARD | TrendKernel, QbarNoise | None]:
    noise = None
    if "noise_qbar_ref_psf" in data:
        noise = QbarNoise(float(data["noise_qbar_ref_psf"]))
    if "trend_trims" not in data:
        return base, noise
    basis = TrendBasis(
        TrimTable(data["trend_trims"]),
        chord_ft,
        mach_terms=bool(int(data["trend_mach_terms"])),
        mach_ref=float(data["trend_mach_ref"]),
        quasi_static=_flag(data, "trend_quasi_static"),
        mach_increment=_flag(data, "trend_mach_increment"),
    )
    return TrendKernel(base, basis, data["trend_prior_sd"], scaling), noise
