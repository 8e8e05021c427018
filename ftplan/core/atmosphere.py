"""International Standard Atmosphere (troposphere + lower stratosphere) and unit conversions.

Internal units (the GP's and the telemetry CSV's): feet, seconds, slug/ft^3, lbf/ft^2 (psf),
radians and rad/s, pounds of fuel and lb/s. Convert at the edges with the constants here.
"""

from __future__ import annotations

import math

import numpy as np

# --- unit conversions (one place for units)
FT_PER_M = 1.0 / 0.3048
M_PER_FT = 0.3048
KT_PER_FPS = 3600.0 / 6076.115485564304
FPS_PER_KT = 6076.115485564304 / 3600.0
SLUGFT3_PER_KGM3 = 0.0019403203259304
KGM3_PER_SLUGFT3 = 1.0 / SLUGFT3_PER_KGM3
LB_PER_KG = 2.2046226218487757
PSF_PER_PA = 0.020885434233150126
PA_PER_INHG = 3386.389
DEG = np.pi / 180.0  # multiply degrees by DEG for radians
G0_FPS2 = 32.174049  # standard gravity, ft/s^2

# --- ISA constants (SI)
_T0 = 288.15  # K
_P0 = 101325.0  # Pa
_L = 0.0065  # K/m
_R = 287.05287  # J/(kg K)
_GAMMA = 1.4
_G0 = 9.80665
_H_TROP = 11000.0  # m
_T_TROP = _T0 - _L * _H_TROP
_P_TROP = _P0 * (_T_TROP / _T0) ** (_G0 / (_L * _R))


def _isa_si(h_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h = np.asarray(h_m, dtype=float)
    t = np.where(h <= _H_TROP, _T0 - _L * h, _T_TROP)
    p = np.where(
        h <= _H_TROP,
        _P0 * (np.maximum(t, 1.0) / _T0) ** (_G0 / (_L * _R)),
        _P_TROP * np.exp(-_G0 * (h - _H_TROP) / (_R * _T_TROP)),
    )
    return t, p


def temperature_k(h_ft: float | np.ndarray) -> np.ndarray:
    return _isa_si(np.asarray(h_ft) * M_PER_FT)[0]


def pressure_psf(h_ft: float | np.ndarray) -> np.ndarray:
    return _isa_si(np.asarray(h_ft) * M_PER_FT)[1] * PSF_PER_PA


def density_slugft3(h_ft: float | np.ndarray) -> np.ndarray:
    t, p = _isa_si(np.asarray(h_ft) * M_PER_FT)
    return p / (_R * t) * SLUGFT3_PER_KGM3


def speed_of_sound_fps(h_ft: float | np.ndarray) -> np.ndarray:
    t, _ = _isa_si(np.asarray(h_ft) * M_PER_FT)
    return np.sqrt(_GAMMA * _R * t) * FT_PER_M


def speed_of_sound_fps_scalar(h_ft: float) -> float:
    """speed_of_sound_fps for one altitude, without numpy's per-call overhead (the climb
    synthesis asks once per sample of every candidate, ~650,000 times a sortie); the same
    operations in the same order, so the same bits."""
    h = h_ft * M_PER_FT
    t = _T0 - _L * h if h <= _H_TROP else _T_TROP
    return math.sqrt(_GAMMA * _R * t) * FT_PER_M


def true_airspeed_fps(mach: float | np.ndarray, h_ft: float | np.ndarray) -> np.ndarray:
    return np.asarray(mach) * speed_of_sound_fps(h_ft)


def dynamic_pressure_psf(mach: float | np.ndarray, h_ft: float | np.ndarray) -> np.ndarray:
    """qbar = 0.5 rho V^2 with V = M a at altitude h (standard day)."""
    v = true_airspeed_fps(mach, h_ft)
    return 0.5 * density_slugft3(h_ft) * v * v
