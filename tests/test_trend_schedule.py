"""Oracle tests of the elevator-schedule trend basis (gp.trend: trim_qs) and the speed term
(gp.trend_mach_increment), belief/trend.py."""

from __future__ import annotations

import numpy as np
import pytest
from test_trend import check_mean_slope

from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.mean import MorelliMean
from ftplan.belief.scaling import InputScaling
from ftplan.belief.trend import TrendBasis, TrendKernel, TrimTable
from ftplan.core.errors import NumericalError

CHORD = 7.79


def _maneuver(mach: float, slope: float, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A slow pull at one condition: de follows alpha on a schedule, plus a dynamic input."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.2
    alpha = 0.05 + 0.04 * np.sin(0.3 * t)
    alpha[:6] = 0.05  # the first second (t <= 1 s: 6 samples) is the trim
    de = -0.02 + slope * (alpha - 0.05) + 0.004 * rng.standard_normal(n)
    de[:6] = -0.02
    x = np.column_stack([
        mach + 0.01 * np.sin(0.1 * t), np.full(n, 1.1e-3), np.full(n, 300.0), np.zeros(n),
        0.02 * np.cos(0.3 * t), np.zeros(n), alpha, de,
    ])  # fmt: skip
    return x, t


def _two() -> tuple[list[np.ndarray], list[np.ndarray], TrimTable]:
    (xa, ta), (xb, tb) = _maneuver(0.5, -0.45, 80, 0), _maneuver(0.85, -0.65, 80, 1)
    return [xa, xb], [ta, tb], TrimTable.from_maneuvers([xa, xb], [ta, tb], 1.0)


def test_schedule_is_the_no_intercept_slope_of_de_on_alpha() -> None:
    xs, ts, trims = _two()
    for x, row in zip(xs, trims.table, strict=True):
        da, dde = x[:, 6] - x[:6, 6].mean(), x[:, 7] - x[:6, 7].mean()
        ref = np.linalg.lstsq(da[:, None], dde, rcond=None)[0][0]
        assert row[4] == pytest.approx(ref, rel=1e-12)
    np.testing.assert_array_equal(trims.schedule(xs[1][:3]), np.full(3, trims.table[1, 4]))
    assert trims.table[0, 4] == pytest.approx(-0.45, abs=0.02)  # the slope it was flown on


def test_within_one_maneuver_a_reparametrisation_of_the_plain_basis() -> None:
    """One maneuver (one s): least squares on [da, dde - s da, qhat] fits the same values as on
    [da, dde, qhat], with c1 = Cm_a + s Cm_de and c2 = Cm_de."""
    xs, _, trims = _two()
    x = xs[0]
    y = -0.5 * (x[:, 6] - 0.05) - 0.9 * (x[:, 7] + 0.02) + 1e-4 * np.sin(np.arange(len(x)))
    plain, qs = TrendBasis(trims, CHORD), TrendBasis(trims, CHORD, quasi_static=True)
    bp = np.linalg.lstsq(plain.features(x), y, rcond=None)[0]
    bq = np.linalg.lstsq(qs.features(x), y, rcond=None)[0]
    np.testing.assert_allclose(qs.features(x) @ bq, plain.features(x) @ bp, atol=1e-12)
    s = trims.table[0, 4]
    np.testing.assert_allclose(bq, [bp[0] + s * bp[1], bp[1], bp[2]], rtol=1e-8)


def test_speed_term_is_mach_minus_the_nearest_trim_mach() -> None:
    xs, _, trims = _two()
    for x, row in zip(xs, trims.table, strict=True):
        h = TrendBasis(trims, CHORD, quasi_static=True, mach_increment=True).features(x)
        np.testing.assert_allclose(h[:, 3], x[:, 0] - x[:6, 0].mean(), atol=1e-15)
        assert row[0] == pytest.approx(x[:6, 0].mean())
    assert TrendBasis(trims, CHORD, mach_increment=True).names[-1] == "d_mach"


@pytest.mark.parametrize(("qs", "dm"), [(True, False), (True, True), (False, True)])
def test_posterior_gradient_matches_finite_differences(qs: bool, dm: bool) -> None:
    xs, _, trims = _two()
    x = np.vstack(xs)
    y = -0.5 * x[:, 6] - 0.9 * x[:, 7] + 0.05 * x[:, 0] + 1e-3 * np.sin(40 * x[:, 6])
    scaling = InputScaling.from_data(x)
    basis = TrendBasis(trims, CHORD, quasi_static=qs, mach_increment=dm)
    sd = np.full(basis.size, 2.0)
    kern = TrendKernel(Matern52ARD(np.full(8, 0.7), 1e-6), basis, sd, scaling)
    gp = GPBelief(x[::2], y[::2], kernel=kern, mean=MorelliMean((0.0,) * 10, CHORD),
                  noise_variance=1e-6, scaling=scaling)  # fmt: skip
    x0 = x[[10, 90, 130]]
    dims = [6, 7, 4, 0]
    g, _ = posterior_gradient(gp, x0, dims)
    for j, d in enumerate(dims):
        check_mean_slope(gp, x0, g[:, j], d)


def test_npz_round_trip_keeps_the_schedule_basis(tmp_path) -> None:
    xs, _, trims = _two()
    x = np.vstack(xs)
    y = -0.5 * x[:, 6] - 0.9 * x[:, 7]
    scaling = InputScaling.from_data(x)
    basis = TrendBasis(trims, CHORD, quasi_static=True)
    kern = TrendKernel(Matern52ARD(np.full(8, 0.7), 1e-6), basis, np.full(3, 2.0), scaling)
    gp = GPBelief(x[::4], y[::4], kernel=kern, mean=MorelliMean((0.0,) * 10, CHORD),
                  noise_variance=1e-6, scaling=scaling)  # fmt: skip
    gp.to_npz(tmp_path / "gp.npz")
    back = GPBelief.from_npz(tmp_path / "gp.npz")
    assert back.kernel.basis.quasi_static
    np.testing.assert_array_equal(back.predict(x[:7])[0], gp.predict(x[:7])[0])


def test_a_table_without_schedules_refuses_the_schedule_basis() -> None:
    trims = TrimTable(np.array([[0.5, 1.1e-3, 0.05, -0.01]]))
    x, _ = _maneuver(0.5, -0.45, 10, 0)
    TrendBasis(trims, CHORD).features(x)  # the plain basis needs no schedule
    with pytest.raises(NumericalError, match="schedule"):
        TrendBasis(trims, CHORD, quasi_static=True).features(x)
