"""An independent reader of a belief file (model/gp.npz, either kind): the posterior by the
formulas of sorties/README.md in plain numpy, without ftplan's code (oracle for the tests)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def posterior_from_file(path: Path, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """Mean and latent variance at xs from model/gp.npz alone (either kind), in plain numpy."""
    d = np.load(path)
    kind = str(d["kind"]) if "kind" in d.files else "exact"
    span = d["scale_upper"] - d["scale_lower"]
    span = np.where(span > 0, span, 1.0)

    def warp(m, b):  # gp.mach_warp: Mach as -ln sqrt(1 - M^2 + b^2), linear past M = 1
        sub = -0.5 * np.log(np.maximum(1.0 - np.minimum(m, 1.0) ** 2, 0.0) + b * b)
        return np.where(m <= 1.0, sub, -np.log(b) + (m - 1.0) / (b * b))

    def scaled(x):
        z = (x - d["scale_lower"]) / span
        if "mach_warp_floor" in d.files:
            b = float(d["mach_warp_floor"])
            lo, hi = warp(d["scale_lower"][0], b), warp(d["scale_upper"][0], b)
            z[:, 0] = (warp(x[:, 0], b) - lo) / (hi - lo)
        return z

    kappa = float(d["broad_ratio"]) if "broad_ratio" in d.files else 0.0  # gp.broad
    rho = float(d["broad_scale"]) if "broad_scale" in d.files else 1.0

    def m52(r):
        return (1 + np.sqrt(5) * r + 5 / 3 * r * r) * np.exp(-np.sqrt(5) * r)

    def k(a, b):  # Matern 5/2 ARD on the scaled inputs, plus kappa of it at rho x the scales
        diff = scaled(a)[:, None, :] - scaled(b)[None]
        r = np.sqrt(((diff / d["length_scales"]) ** 2).sum(-1))
        return d["signal_variance"] * (m52(r) + kappa * m52(r / rho))

    def prior_mean(x):  # Morelli's model (paper eq. morelli), V = sqrt(2 qbar / rho)
        a, de, v = x[:, 6], x[:, 7], np.sqrt(2 * x[:, 2] / x[:, 1])
        qt = x[:, 4] * float(d["mean_chord_ft"]) / (2 * v)
        f = [np.ones_like(a), a, qt, de, a * qt, a * a * qt, a * a * de, a**3 * qt, a**3 * de, a**4]
        return np.column_stack(f) @ d["mean_theta"]

    s2 = float(d["signal_variance"]) * (1.0 + kappa)  # k(x, x)
    if kind == "sparse":  # A = I + stat_a, mean = m + phi^T A^-1 stat_b, phi = Lz^-1 k(Z, x*)
        z = d["inducing"]
        lz = np.linalg.cholesky(k(z, z) + float(d["inducing_jitter"]) * np.eye(z.shape[0]))
        a = np.eye(z.shape[0]) + stat_a(d, z.shape[0])
        phi = np.linalg.solve(lz, k(z, xs))
        mean = prior_mean(xs) + phi.T @ np.linalg.solve(a, d["stat_b"])
        var = s2 - (phi * phi).sum(0) + (phi * np.linalg.solve(a, phi)).sum(0)
        return mean, var, kind
    x, y = d["x"], d["y"]  # the exact GP, by the textbook formulas
    kxx = k(x, x) + float(d["noise_variance"]) * np.eye(x.shape[0])
    ks = k(x, xs)
    mean = prior_mean(xs) + ks.T @ np.linalg.solve(kxx, y - prior_mean(x))
    var = s2 - (ks * np.linalg.solve(kxx, ks)).sum(0)
    return mean, var, kind


def stat_a(d, m: int) -> np.ndarray:
    """stat_a from the file: its row-major upper triangle mirrored (sorties/README.md)."""
    a = np.zeros((m, m))
    a[np.triu_indices(m)] = d["stat_a_upper"]
    return np.triu(a) + np.triu(a, 1).T
