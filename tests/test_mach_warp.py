"""gp.mach_warp (belief/warp.py): the warp against its closed form, the scaling's round trip,
and a warped belief surviving its own file."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ftplan.belief.gp import GPBelief
from ftplan.belief.scaling import InputScaling
from ftplan.belief.warp import MachWarp
from ftplan.settings import load_settings


def test_warp_is_log_inverse_prandtl_glauert_below_mach_one() -> None:
    w = MachWarp(0.3)
    m = np.array([0.0, 0.5, 0.8, 0.95])
    # independent: beta^2 = 1 - M^2, u = -log(sqrt(beta^2 + b^2))
    expect = -np.log(np.sqrt(1.0 - m**2 + 0.09))
    assert np.allclose(w.forward(m), expect, atol=1e-14)


def test_warp_is_monotone_c1_and_invertible() -> None:
    w = MachWarp(0.3)
    m = np.linspace(0.0, 1.5, 3001)
    u = w.forward(m)
    assert np.all(np.diff(u) > 0)
    assert np.allclose(w.inverse(u), m, atol=1e-12)
    h = 1e-6  # slopes either side of M = 1 agree (1 / b^2)
    left = (w.forward(1.0) - w.forward(1.0 - h)) / h
    right = (w.forward(1.0 + h) - w.forward(1.0)) / h
    assert left == pytest.approx(1 / 0.09, rel=1e-4)
    assert right == pytest.approx(1 / 0.09, rel=1e-9)


def test_warp_rejects_a_bad_floor() -> None:
    with pytest.raises(ValueError):
        MachWarp(0.0)


def test_scaling_maps_the_warped_mach_to_unit_range_and_back() -> None:
    lo, hi = np.array([0.4, 0.0]), np.array([1.05, 2.0])
    s = InputScaling(lo, hi, MachWarp(0.3))
    x = np.array([[0.4, 1.0], [1.05, 0.5], [0.9, 2.0]])
    z = s.transform(x)
    assert z[0, 0] == pytest.approx(0.0) and z[1, 0] == pytest.approx(1.0)
    assert np.allclose(z[:, 1], x[:, 1] / 2.0)  # other inputs stay affine
    assert np.allclose(s.inverse(z), x, atol=1e-12)
    plain = InputScaling(lo, hi).transform(x)
    assert plain[2, 0] == pytest.approx(0.5 / 0.65)  # the paper's affine map is unchanged


def test_warped_belief_round_trips_its_file(tmp_path) -> None:
    base = load_settings(profile="ftplan")
    gp = dataclasses.replace(
        base.gp, mach_warp="prandtl_glauert", mach_warp_floor=0.3, max_fit_points=0, restarts=0
    )
    settings = dataclasses.replace(base, gp=gp)
    rng = np.random.default_rng(3)
    n = 40
    x = np.column_stack(
        [
            rng.uniform(0.5, 1.0, n),
            np.full(n, 1.5e-3),
            rng.uniform(200, 900, n),
            np.zeros(n),
            rng.uniform(-0.2, 0.2, n),
            np.zeros(n),
            rng.uniform(-0.1, 0.2, n),
            rng.uniform(-0.1, 0.1, n),
        ]
    )
    y = -0.5 * x[:, 6] * (1 + 2 * (x[:, 0] > 0.9)) + 1e-3 * rng.standard_normal(n)
    b = GPBelief.fit(x, y, settings)
    assert b.scaling.mach_warp == MachWarp(0.3)
    b.to_npz(tmp_path / "gp.npz")
    back = GPBelief.from_npz(tmp_path / "gp.npz")
    assert back.scaling.mach_warp == MachWarp(0.3)
    grid = x[:7] + 0.01
    for a, c in zip(b.predict(grid), back.predict(grid), strict=True):
        assert np.allclose(a, c, rtol=1e-9, atol=1e-15)
