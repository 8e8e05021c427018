"""Short-period check: the approximation against the 2-state eigenproblem, and the T-38 run."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ftplan.cli import app
from ftplan.evaluation.shortperiod import HISTORY, Condition, altitude_for, short_period


def test_altitude_for_a_standard_day_table_value() -> None:
    # ISA at 20,000 ft: 972.5 psf (46.56 kPa); qbar = 0.7 p M^2 = 333.6 psf at M0.70
    assert altitude_for(0.70, 0.7 * 972.5 * 0.49) == pytest.approx(20000.0, abs=30.0)


def test_short_period_matches_the_eigenvalues_of_the_two_state_model() -> None:
    """alpha_dot = Z_a/U alpha + q; q_dot = (M_a + M_adot Z_a/U) alpha + (M_q + M_adot) q."""
    u, qbar, area, chord, iyy, weight = 700.0, 400.0, 170.0, 7.79, 29000.0, 11000.0
    cm_a, dcm_dq, cz_a = -0.6, -0.1, -4.5  # Cm_q = -18, an underdamped short period
    c = Condition(0.7, qbar, 20000.0, u, np.zeros(8))
    w_hz, zeta = short_period(cm_a, dcm_dq, cz_a, c, weight, iyy, area, chord)
    m_q = dcm_dq * 2 * u / chord * qbar * area * chord**2 / (2 * iyy * u)
    m_a = qbar * area * chord * cm_a / iyy
    z_a = cz_a * qbar * area * 32.174049 / weight
    m_ad = m_q / 3.0
    a = np.array([[z_a / u, 1.0], [m_a + m_ad * z_a / u, m_q + m_ad]])
    lam = np.linalg.eigvals(a)[0]
    assert lam.imag != 0.0
    assert 2 * math.pi * w_hz == pytest.approx(abs(lam), rel=1e-9)
    assert zeta == pytest.approx(-lam.real / abs(lam), rel=1e-9)


def test_the_21_historical_points() -> None:
    assert len(HISTORY) == 21
    assert HISTORY[0] == (0.71, 513, 0.72, 0.32) and HISTORY[-1] == (1.09, 653, 0.83, 0.17)


@pytest.mark.slow
def test_report_short_period_on_an_import(t38_fitted: Path, tmp_path: Path) -> None:
    out = tmp_path / "t38"
    shutil.copytree(t38_fitted, out)
    res = CliRunner().invoke(app, ["report", str(out), "--short-period", "--json"])
    assert res.exit_code == 0, res.output
    rep = json.loads(res.stdout)
    assert len(rep["rows"]) == 21
    for key in ("omega_hz_gp", "omega_hz_linear", "zeta_gp", "zeta_linear"):
        assert rep["rmse"][key] is None or rep["rmse"][key] >= 0.0
    assert Path(rep["figure"]).name == "short_period.png" and Path(rep["figure"]).exists()


@pytest.mark.slow
def test_validate_and_short_period_in_one_json(t38_fitted: Path, tmp_path: Path) -> None:
    """--validate --short-period --json: both reports, one object (not just the first)."""
    out = tmp_path / "t38"
    shutil.copytree(t38_fitted, out)
    args = ["report", str(out), "--validate", "--short-period", "--json"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    rep = json.loads(res.stdout)
    assert set(rep) == {"validation", "short_period"}
    assert len(rep["short_period"]["rows"]) == 21
    assert all("trim_linear_rmse" in e and "zero_rmse" in e for e in rep["validation"]["events"])
