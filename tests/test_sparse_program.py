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
from file_reader import posterior_from_file

ROOT = Path(__file__).resolve().parents[1]
SWITCH = 400  # tiny on purpose (ftplan: 4,000): sortie 1 ends below it, sortie 2 above
M = 420  # the 390-point grid and 30 inducing points chosen from the data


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
        mean, var, kind = posterior_from_file(model / "gp.npz", g["grid"])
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
