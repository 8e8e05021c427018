"""Cm from telemetry: the GP's target value at every recorded sample.

Two ways, chosen per recording:

* "moment" - when the pitch-moment channel `m_pitch_lbft` is present and finite in every
  row (the JSBSim stand-in sends its aerodynamic moment about the CG; X-Plane's
  `M_total` / DATA row 15 can be sent too): Cm = M / (qbar S cbar). Exact for the stand-in.
  X-Plane's moment is the total one; subtract a thrust moment if you know it.
* "pitch_rate" - otherwise, from pitch acceleration (rigid-body pitch equation):
      M_aero = Iyy*qdot + (Ixx - Izz)*P*R + Ixz*(P^2 - R^2) - M_thrust
  with qdot from a Savitzky-Golay differentiator of Q (local cubic over 5 samples, 0.8 s at
  5 Hz), which smooths noise in Q rather than amplifying it. The thrust moment is subtracted
  when known (`thrust_moment_lbft`, or an `m_prop_lbft` column); on the F-16 stand-in it is
  up to |0.008| in Cm, so leaving it out biases Cm by that much. Inertias come from the
  aircraft config at every sample (ftplan/inertia.py: constant for the F-16, whose fuel adds
  ~3% to Iyy, ~1e-4 in Cm; fuel-dependent where the config names a model, e.g. the T-38A's
  from its left/right tank quantities). On 5 Hz
  stand-in porpoises the RMS error against truth was 0.001 (M0.7, 0.5 g/s) to 0.006 (M0.5
  and M1.0 at 1.5 g/s); with JSBSim's exact qdot the equation closes to 1e-4, so the error is
  the 5 Hz differentiation of fast pitch motion. Expect more at the ends of a recording and
  across gaps, where the differentiator is one-sided.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.signal import savgol_filter

from ftplan.aero.inertia import inertia_at
from ftplan.core.errors import FtplanError
from ftplan.settings import Aircraft

SG_WINDOW = 5  # samples (odd): 0.8 s at 5 Hz; wider windows blur 1.5 g/s porpoises
SG_ORDER = 3  # local cubic: on stand-in data this beat central differences and SG(5|7, 2)


class MomentError(FtplanError):
    """The telemetry lacks what Cm needs (a channel missing, too few samples)."""


def _columns(tel: Any) -> Mapping[str, np.ndarray]:
    cols = getattr(tel, "columns", tel)  # a Telemetry object or a plain column mapping
    if not isinstance(cols, Mapping):
        raise MomentError("telemetry must be a mapping of channel name -> array")
    return cols


def _get(cols: Mapping[str, np.ndarray], name: str) -> np.ndarray:
    if name not in cols:
        raise MomentError(f"telemetry has no {name!r} channel, needed for Cm")
    return np.asarray(cols[name], dtype=float)


def pitch_acceleration(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """qdot (rad/s^2) by a Savitzky-Golay derivative; non-uniform sampling falls back to
    np.gradient (second-order central differences)."""
    if len(q) < 3:
        raise MomentError(f"need at least 3 samples to differentiate Q, got {len(q)}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise MomentError("time_s must increase to differentiate Q")
    uniform = np.allclose(dt, dt.mean(), rtol=0.05)
    if uniform and len(q) >= SG_WINDOW:
        return savgol_filter(q, SG_WINDOW, SG_ORDER, deriv=1, delta=float(dt.mean()), mode="interp")
    return np.gradient(q, t)


def cm_from_telemetry(
    tel: Any, aircraft: Aircraft, thrust_moment_lbft: np.ndarray | None = None
) -> tuple[np.ndarray, str]:
    """(Cm per sample, method) with method "moment" or "pitch_rate" (module docstring)."""
    cols = _columns(tel)
    qbar = _get(cols, "qbar_psf")
    ref = qbar * aircraft.wing_area_ft2 * aircraft.mean_chord_ft
    if np.any(~np.isfinite(ref)) or np.any(ref <= 0):
        raise MomentError("qbar_psf must be finite and positive for Cm")
    if "m_pitch_lbft" in cols:
        m = np.asarray(cols["m_pitch_lbft"], dtype=float)
        if len(m) and np.all(np.isfinite(m)):
            return m / ref, "moment"
    time_col = "sim_time_s" if _finite(cols, "sim_time_s") else "time_s"
    t = _get(cols, time_col)
    p, q, r = _get(cols, "p_rads"), _get(cols, "q_rads"), _get(cols, "r_rads")
    inertia = inertia_at(aircraft, cols, len(q))
    qdot = pitch_acceleration(t, q)
    m_total = (
        inertia.iyy * qdot + (inertia.ixx - inertia.izz) * p * r + inertia.ixz * (p * p - r * r)
    )
    if thrust_moment_lbft is None and _finite(cols, "m_prop_lbft"):
        thrust_moment_lbft = np.asarray(cols["m_prop_lbft"], dtype=float)
    if thrust_moment_lbft is not None:
        m_total = m_total - np.asarray(thrust_moment_lbft, dtype=float)
    return m_total / ref, "pitch_rate"


def _finite(cols: Mapping[str, np.ndarray], name: str) -> bool:
    return (
        name in cols
        and len(cols[name]) > 0
        and bool(np.all(np.isfinite(np.asarray(cols[name], dtype=float))))
    )
