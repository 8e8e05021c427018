"""Closed-form derivative posterior against finite differences of the posterior itself.

Oracles: the mean derivative against a 4th-order central difference of GPBelief.predict's mean;
the derivative variance against a Richardson-extrapolated second mixed difference of the
posterior covariance c(a, b) = k(a, b) - k(a, X) Ky^-1 k(X, b), built here from the kernel
function alone (no kernel derivative). The difference c(x+h, x+h) - c(x+h, x-h) - c(x-h, x+h)
+ c(x-h, x-h) is taken in its bilinear form, [k(x+h,.) - k(x-h,.)] before the Ky^-1 quadratic
form, which is the same number without cancelling four O(1) covariances against each other.
"""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from typer.testing import CliRunner

from ftplan.belief import STATE_NAMES
from ftplan.belief.derivatives import mean_gradient, posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.mean import MorelliMean
from ftplan.belief.scaling import InputScaling
from ftplan.cli import app
from ftplan.sortie.folder import Sortie

EXAMPLE = Path(__file__).resolve().parent.parent / "sorties" / "example"
REL = 1e-6


def _mean_fd(belief: GPBelief, x: np.ndarray, d: int, h: float) -> np.ndarray:
    def f(step: float) -> np.ndarray:
        xs = x.copy()
        xs[:, d] += step
        return belief.predict(xs)[0]

    return (8.0 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12.0 * h)


def _var_fd(belief: GPBelief, x: np.ndarray, d: int, h: float) -> np.ndarray:
    k, z, chol = belief.kernel, belief.train_scaled, belief.cholesky

    def second_difference(step: float) -> np.ndarray:
        out = []
        for row in x:
            up, down = row.copy(), row.copy()
            up[d] += step
            down[d] -= step
            zp, zm = belief.scaled(up), belief.scaled(down)
            prior = k(zp, zp)[0, 0] - 2.0 * k(zp, zm)[0, 0] + k(zm, zm)[0, 0]
            u = sla.solve_triangular(chol, (k(z, zp) - k(z, zm))[:, 0], lower=True)
            out.append((prior - u @ u) / (4.0 * step * step))
        return np.array(out)

    return (4.0 * second_difference(h) - second_difference(2 * h)) / 3.0  # Richardson


def _step(belief: GPBelief, d: int, rel: float) -> float:
    """A step of `rel` length scales, in physical units."""
    return rel * belief.scaling.span[d] * belief.kernel.length_scales[d]


@pytest.fixture(scope="module")
def synthetic(settings) -> GPBelief:
    """60 random states over the flight box, a smooth Cm, every length scale of order 1."""
    rng = np.random.default_rng(7)
    lo = np.array([0.5, 0.0012, 150.0, -0.1, -0.2, -0.1, -0.15, -0.1])
    hi = np.array([1.0, 0.0016, 700.0, 0.1, 0.2, 0.1, 0.25, 0.05])
    x = lo + (hi - lo) * rng.random((60, 8))
    y = (
        0.02 * np.sin(3 * x[:, 6])
        - 0.5 * x[:, 7]
        + 0.01 * x[:, 0] * x[:, 4]
        + 0.01 * rng.random(60)
    )
    mean = MorelliMean(settings.mean_coefficients.vector(), settings.aircraft.mean_chord_ft)
    ls = np.array([0.6, 1.3, 0.9, 1.1, 0.7, 1.5, 0.4, 0.8])
    return GPBelief(
        x,
        y,
        kernel=Matern52ARD(ls, 2e-3),
        mean=mean,
        noise_variance=1e-4,
        scaling=InputScaling.from_data(x),
    )


def test_mean_and_variance_of_every_partial_match_finite_differences(synthetic):
    x = synthetic.x[:5] + 0.01 * (synthetic.scaling.span / 3.0)  # off the training points too
    x = np.vstack([x, synthetic.x[10:13]])  # and on them
    mean, var = posterior_gradient(synthetic, x, range(8))
    assert mean.shape == var.shape == (8, 8)
    for d in range(8):
        fd_mean = _mean_fd(synthetic, x, d, _step(synthetic, d, 1e-3))
        fd_var = _var_fd(synthetic, x, d, _step(synthetic, d, 3e-4))
        np.testing.assert_allclose(mean[:, d], fd_mean, rtol=REL, err_msg=STATE_NAMES[d])
        np.testing.assert_allclose(var[:, d], fd_var, rtol=REL, err_msg=STATE_NAMES[d])


def test_example_sortie_trim_line_derivatives_match_finite_differences():
    """The real use: the example sortie's belief at its own 1 g trim states."""
    from ftplan.evaluation.stability import DIMS, trim_line

    sortie = Sortie.load(EXAMPLE)
    state = sortie.model.load()
    x = trim_line(sortie.settings, state.models)
    mean, var = posterior_gradient(state.belief, x, DIMS)
    for j, name in enumerate(DIMS):
        d = STATE_NAMES.index(name)
        fd_mean = _mean_fd(state.belief, x, d, _step(state.belief, d, 1e-3))
        fd_var = _var_fd(state.belief, x, d, _step(state.belief, d, 3e-4))
        np.testing.assert_allclose(mean[:, j], fd_mean, rtol=REL, err_msg=name)
        np.testing.assert_allclose(var[:, j], fd_var, rtol=REL, err_msg=name)


def test_far_from_data_the_derivative_reverts_to_the_prior(synthetic):
    """Far outside the data: mean = the Morelli mean's own slope, variance = 5/3 s2 / l^2."""
    far = synthetic.x[:1].copy()
    far[0, 6] += 200 * synthetic.scaling.span[6]
    mean, var = posterior_gradient(synthetic, far, ["alpha_rad"])
    assert mean[0, 0] == pytest.approx(mean_gradient(synthetic.mean, far)[0, 6], rel=1e-9)
    ls = synthetic.kernel.length_scales[6] * synthetic.scaling.span[6]
    assert var[0, 0] == pytest.approx(5.0 / 3.0 * synthetic.kernel.signal_variance / ls**2)


def test_dimension_names_and_bad_input(synthetic):
    by_name = posterior_gradient(synthetic, synthetic.x[:2], ["alpha_rad", "de_rad"])
    by_index = posterior_gradient(synthetic, synthetic.x[:2], [6, 7])
    np.testing.assert_array_equal(by_name[0], by_index[0])
    with pytest.raises(ValueError, match="unknown state"):
        posterior_gradient(synthetic, synthetic.x[:2], ["beta"])
    with pytest.raises(ValueError, match=r"\(m, 8\)"):
        posterior_gradient(synthetic, synthetic.x[:2, :7], [6])


def test_trim_line_and_derived_quantities(settings):
    """Trim states fly 1 g on the fitted lift model; Cm_qhat is the slope along qhat = Q c/2V;
    static margin = -Cm_alpha / CL_alpha."""
    from ftplan.evaluation.stability import derivative_table, trim_line

    sortie = Sortie.load(EXAMPLE)
    state = sortie.model.load()
    x = trim_line(settings, state.models)
    ac = settings.aircraft
    weight = ac.zero_fuel_weight_lb + settings.flight.initial_fuel_lb
    cl = state.models.lift.cl(x[:, 6], x[:, 0])
    np.testing.assert_allclose(cl * x[:, 2] * ac.wing_area_ft2, weight, rtol=1e-12)
    np.testing.assert_allclose(x[:, 7], state.models.trim.de_rad(x[:, 2]))
    table = derivative_table(state.belief, state.models, settings)
    chord = ac.mean_chord_ft
    for row, st in zip(table["rows"], x, strict=True):
        v = np.sqrt(2 * st[2] / st[1])
        h = 1e-5  # in qhat
        up, down = st.copy(), st.copy()
        up[4] += h * 2 * v / chord
        down[4] -= h * 2 * v / chord
        fd = (state.belief.predict(up)[0][0] - state.belief.predict(down)[0][0]) / (2 * h)
        # checks the 2V/cbar factor (a wrong V is an O(1) error); rel 1e-5 = round-off of this
        # 2-point difference on an ill-conditioned belief (the 1e-6 oracle is the test above)
        assert row["cm_qhat"] == pytest.approx(fd, rel=1e-5)
        assert row["static_margin"] == pytest.approx(-row["cm_alpha"] / row["cl_alpha"])
        assert row["cm_alpha_true"] is None


def test_true_control_derivative_matches_the_jsbsim_table(settings):
    """f16.xml CmDh between de = -0.218 and 0 rad: slope -0.532 (alpha 0) / -0.528 (alpha 5 deg)
    per rad; the CG transfer of the tail's lift adds little."""
    from ftplan.sim.truth import true_cm_gradient

    state = np.array([[0.7, 0.001496, 350.0, 0.0, 0.0, 0.0, 2.0 * np.pi / 180, -0.05]])
    g = true_cm_gradient(state, settings, ("de_rad",))
    assert g[0, 0] == pytest.approx(-0.53, abs=0.01)


def test_report_derivatives_cli(tmp_path):
    shutil.copytree(EXAMPLE, tmp_path / "s")
    runner = CliRunner()
    res = runner.invoke(
        app, ["report", str(tmp_path / "s"), "--derivatives", "--json", "--figures", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    (d,) = data["derivatives"]
    machs = [r["mach"] for r in d["rows"]]
    assert machs == pytest.approx([0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
    for r in d["rows"]:
        assert r["cm_alpha_sd"] > 0 and r["cm_alpha_true"] is not None  # stand-in: truth beside
    for key, n in d["coverage_2sigma"].items():  # the count of rows whose truth is in the band
        inside = [abs(r[key] - r[f"{key}_true"]) <= 2 * r[f"{key}_sd"] for r in d["rows"]]
        assert n == sum(inside)
    for suffix in ("png", "svg"):
        assert (tmp_path / f"derivatives_s.{suffix}").stat().st_size > 1000
        assert str(tmp_path / f"derivatives_s.{suffix}") in data["figures"]
    res = runner.invoke(app, ["report", str(tmp_path / "s"), "--derivatives"])
    assert res.exit_code == 0 and "Cm_α" in res.stdout and "static margin" in res.stdout


def test_without_truth_the_table_has_none(tmp_path):
    """An X-Plane sortie (no true Cm stored at fit-baseline) gets estimates only."""
    from rich.console import Console

    from ftplan.evaluation.stability import render_table, sortie_derivatives

    shutil.copytree(EXAMPLE, tmp_path / "x")
    grid = tmp_path / "x" / "model" / "grid.npz"
    with np.load(grid) as g:
        np.savez(grid, grid=g["grid"], weights=g["weights"])
    d = sortie_derivatives(Sortie.load(tmp_path / "x"))
    assert d["coverage_2sigma"] is None
    assert all(r["cm_alpha_true"] is None and r["cm_alpha_sd"] > 0 for r in d["rows"])
    console = Console(width=140, record=True, file=io.StringIO())
    console.print(render_table(d))
    assert "truth inside" not in console.export_text()
