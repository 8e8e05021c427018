"""The ISA: published values (an independent source) and the scalar fast path's bits."""

import numpy as np
import pytest

from ftplan.core.atmosphere import (
    FT_PER_M,
    density_slugft3,
    pressure_psf,
    speed_of_sound_fps,
    speed_of_sound_fps_scalar,
    temperature_k,
)


@pytest.mark.parametrize(
    ("h_m", "t_k", "p_pa", "rho_kgm3", "a_ms"),
    [  # U.S. Standard Atmosphere 1976 tables (geopotential altitude)
        (0.0, 288.15, 101325.0, 1.2250, 340.294),
        (5000.0, 255.65, 54019.9, 0.73612, 320.529),
        (11000.0, 216.65, 22632.1, 0.36392, 295.070),
        (15000.0, 216.65, 12044.6, 0.19367, 295.070),
    ],
)
def test_isa_matches_the_standard_atmosphere_tables(
    h_m: float, t_k: float, p_pa: float, rho_kgm3: float, a_ms: float
) -> None:
    h_ft = h_m * FT_PER_M
    assert float(temperature_k(h_ft)) == pytest.approx(t_k, abs=0.01)
    assert float(pressure_psf(h_ft)) / 0.020885434233150126 == pytest.approx(p_pa, rel=2e-5)
    assert float(density_slugft3(h_ft)) / 0.0019403203259304 == pytest.approx(rho_kgm3, rel=5e-5)
    assert float(speed_of_sound_fps(h_ft)) / FT_PER_M == pytest.approx(a_ms, rel=2e-6)


def test_scalar_speed_of_sound_is_bit_identical_to_the_array_form() -> None:
    # the climb synthesis uses the scalar form; campaigns must not move by a bit because of it
    hs = np.random.default_rng(0).uniform(-2000.0, 60000.0, 5000)
    hs = np.concatenate([hs, [0.0, 11000.0 * FT_PER_M]])
    assert all(speed_of_sound_fps_scalar(float(h)) == float(speed_of_sound_fps(h)) for h in hs)
