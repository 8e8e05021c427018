"""A program whose belief crosses gp.sparse_above (issue 23): the model store's kind turns sparse
at the update that takes n past the switch and stays sparse in the next sortie's fit, and the
sparse belief, rebuilt from its file in plain numpy (sorties/README.md's formulas), keeps a sane
2-sigma coverage of the stand-in's true Cm (a known function, the simulator's tables, not the
GP); the coverage `program status` reports is the one computed here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SWITCH = 400  # tiny on purpose (ftplan: 4,000): sortie 1 ends below it, sortie 2 above
M = 420  # the 390-point grid and 30 inducing points chosen from the data


def _posterior_from_file(path: Path, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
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

    def k(a, b):  # Matern 5/2 ARD on the scaled inputs
        diff = scaled(a)[:, None, :] - scaled(b)[None]
        r = np.sqrt(((diff / d["length_scales"]) ** 2).sum(-1))
        return d["signal_variance"] * (1 + np.sqrt(5) * r + 5 / 3 * r * r) * np.exp(-np.sqrt(5) * r)

    def prior_mean(x):  # Morelli's model (paper eq. morelli), V = sqrt(2 qbar / rho)
        a, de, v = x[:, 6], x[:, 7], np.sqrt(2 * x[:, 2] / x[:, 1])
        qt = x[:, 4] * float(d["mean_chord_ft"]) / (2 * v)
        f = [np.ones_like(a), a, qt, de, a * qt, a * a * qt, a * a * de, a**3 * qt, a**3 * de, a**4]
        return np.column_stack(f) @ d["mean_theta"]

    s2 = float(d["signal_variance"])
    if kind == "sparse":  # A = I + stat_a, mean = m + phi^T A^-1 stat_b, phi = Lz^-1 k(Z, x*)
        z = d["inducing"]
        lz = np.linalg.cholesky(k(z, z) + float(d["inducing_jitter"]) * np.eye(z.shape[0]))
        a = np.eye(z.shape[0]) + _stat_a(d, z.shape[0])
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


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_program_crossing_the_switch_turns_sparse_and_stays_calibrated(tmp_path: Path) -> None:
    from ftplan.program.fly import fly_next
    from ftplan.program.folder import Program
    from ftplan.program.progress import program_status

    base = yaml.safe_load((ROOT / "configs" / "ftplan.yaml").read_text())
    assert base["gp"]["kind"] == "sparse"
    base["gp"].update(sparse_above=SWITCH, inducing_points=M)
    config = tmp_path / "ftplan.yaml"  # its aircraft and coefficient files resolve in configs/
    config.write_text(yaml.safe_dump(base))
    never = tmp_path / "never.yaml"
    never.write_text("cm_2sigma: {level: 1.0e-9}\n")
    prog = Program.create(tmp_path / "p", policy="greedy", cards=4, spec_file=never, seed=3,
                          config=config)  # fmt: skip
    for _ in range(3):  # sortie 2 crosses at an update, sortie 3 is fitted sparse from its start
        fly_next(prog)
    rows = program_status(prog)["sorties"]
    kinds, covs = [], []
    for row in rows:
        model = Path(row["folder"]) / "model"
        g = np.load(model / "grid.npz")
        mean, var, kind = _posterior_from_file(model / "gp.npz", g["grid"])
        kinds.append((kind, row["n_train"]))
        # 2-sigma coverage of the true Cm over the reachable grid, weighted (calibration.py)
        inside = np.abs(mean - g["true_cm"]) <= 2 * np.sqrt(np.maximum(var, 1e-12))
        covs.append(float(g["weights"] @ inside))
        assert covs[-1] == pytest.approx(row["coverage_2sigma"], abs=1e-6)  # what status says
    (k1, n1), (k2, n2), (k3, n3) = kinds
    assert k1 == "exact" and n1 <= SWITCH < n2 < n3 and k2 == k3 == "sparse"
    with np.load(Path(rows[2]["folder"]) / "model" / "gp.npz") as d:
        assert d["inducing"].shape[0] == M < n2  # a real approximation, not Z = X
    # sane calibration on the known truth (0.954 for a calibrated Gaussian), and no fall past
    # the switch beyond a few grid points' weight
    assert min(covs[1:]) >= 0.85 and min(covs[1:]) >= covs[0] - 0.05, covs


def _stat_a(d, m: int) -> np.ndarray:
    """stat_a from the file: its row-major upper triangle mirrored (sorties/README.md)."""
    a = np.zeros((m, m))
    a[np.triu_indices(m)] = d["stat_a_upper"]
    return np.triu(a) + np.triu(a, 1).T
