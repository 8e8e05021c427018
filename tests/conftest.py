"""Shared fixtures."""

from __future__ import annotations

import shutil
import socket
from collections.abc import Callable
from pathlib import Path

import pytest

from ftplan.aero import AeroModels, FuelModel, LiftModel, TrimModel
from ftplan.maneuvers.profile import action_space
from ftplan.maneuvers.synthesis import Candidate, synthesize
from ftplan.settings import Settings, load_settings


@pytest.fixture(scope="session")
def settings() -> Settings:
    """The paper's settings (tests that check the paper's numbers use these)."""
    return load_settings(profile="paper")


@pytest.fixture(scope="session")
def ftplan_settings() -> Settings:
    """The default `ftplan` profile: envelope scaling, MAP hyperparameters, refit."""
    return load_settings(profile="ftplan")


@pytest.fixture(scope="session")
def models() -> AeroModels:
    """Hand-set lift, fuel-flow and trim models (no baseline fit needed)."""
    return AeroModels(
        LiftModel(cl0=0.05, a0=3.3, b0=3.3), FuelModel((0.2, 1.0, -0.1)), TrimModel(-0.02, -10.0)
    )


@pytest.fixture(scope="session")
def candidates(settings, models) -> list[Candidate]:
    """All 136 maneuvers of the action space synthesized with `models`."""
    return [synthesize(m, models, settings) for m in action_space(settings.action_space)]


@pytest.fixture(scope="session")
def world(settings, models):
    """A planning problem: a GP on the baseline's synthesized states (noisy), the evaluation
    grid and its weights."""
    import numpy as np

    from ftplan.belief.gp import GPBelief
    from ftplan.planners.acquisition import evaluation_grid, grid_weights

    rng = np.random.default_rng(3)
    x = np.vstack([synthesize(m, models, settings).states for m in settings.baseline])
    x = x + rng.normal(0, 1, x.shape) * [0.003, 1e-6, 1.0, 0.003, 0.003, 0.003, 0.003, 0.002]
    belief = GPBelief.from_settings(x, rng.normal(0, 0.02, len(x)), settings, np.full(8, 0.3), 1e-3)
    return belief, evaluation_grid(settings, models), grid_weights(settings)


T38_EXTRACT = Path(__file__).resolve().parent / "samples" / "t38" / "rollercoasters_extract.csv"
T38_MAP = Path(__file__).resolve().parents[1] / "configs" / "import" / "t38-tps.yaml"


@pytest.fixture(scope="session")
def t38_fitted(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The T-38 extract imported (greedy) and fit-baseline run once; copy it before changing it.

    The shipped map with a cheaper hyperparameter search: the tests using it are about wiring.
    """
    from ftplan.cycle import fit_baseline
    from ftplan.importer import import_flight_test
    from ftplan.sortie.folder import Sortie

    root = tmp_path_factory.mktemp("t38")
    shutil.copy(T38_EXTRACT, root / "rollercoasters.csv")
    text = T38_MAP.read_text()
    cheap = text.replace("max_fit_points: 500", "max_fit_points: 80\n    max_iterations: 300")
    assert cheap != text
    (root / "t38-fast.yaml").write_text(cheap)
    out = root / "sortie"
    import_flight_test(root / "rollercoasters.csv", out, root / "t38-fast.yaml", policy="greedy")
    fit_baseline(Sortie.load(out))
    return out


@pytest.fixture
def free_udp_port() -> Callable[[], int]:
    """A function returning a loopback UDP port that was free a moment ago."""

    def pick() -> int:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    return pick
