"""Short-period frequency and damping from fitted models, against historical T-38 results.

At a flight condition (Mach, qbar) the aircraft is trimmed at 1 g with the sortie's fitted
lift and trim models; the pitch and normal-force derivatives there come from either

* the GP: dCm/dalpha and dCm/dQ by the closed-form posterior gradient (belief/derivatives.py),
  and dC_Z/dalpha from a second GP fitted to C_Z = -Nz W / (qbar S) (zero mean), or
* the linear equation-error models: least squares of Cm and of C_Z on [1, the 8 states].

Short-period approximation (facts.md section 5, as in the published T-38 analysis):
    Cm_q = dCm/dQ 2U/cbar,  M_q = Cm_q qbar S cbar^2 / (2 Iyy U),
    M_alpha = qbar S cbar Cm_alpha / Iyy,
    Z_alpha = C_Z_alpha qbar S g / W,  omega_sp = sqrt(Z_alpha M_q / U - M_alpha)  (rad/s; in Hz),
    zeta_sp = -(M_q + M_q/3 + Z_alpha/U) / (2 omega_sp)   (M_alpha_dot taken as M_q/3).
"""

from __future__ import annotations

import dataclasses
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftplan.aero import AeroModels
from ftplan.aero.inertia import inertia_at
from ftplan.belief import STATE_NAMES
from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.gp import GPBelief
from ftplan.core.atmosphere import G0_FPS2, density_slugft3, pressure_psf
from ftplan.core.errors import SortieError
from ftplan.core.fileio import atomic_write_bytes
from ftplan.evaluation.validation import LinearModel, event_data
from ftplan.settings import MeanCoefficients, Settings
from ftplan.sortie.data import telemetry
from ftplan.sortie.folder import Sortie

# Historical T-38 short-period results (facts.md section 5): Mach, qbar psf, omega_sp Hz, zeta_sp.
HISTORY: tuple[tuple[float, float, float, float], ...] = (
    (0.71, 513, 0.72, 0.32), (0.71, 203, 0.38, 0.29), (1.08, 458, 0.90, 0.22),
    (0.91, 498, 0.86, 0.32), (0.90, 551, 0.64, 0.36), (0.70, 334, 0.46, 0.31),
    (0.50, 170, 0.34, 0.31), (0.90, 551, 0.66, 0.38), (0.70, 334, 0.47, 0.34),
    (0.50, 170, 0.34, 0.35), (0.90, 551, 0.65, 0.33), (0.70, 334, 0.49, 0.31),
    (0.35, 125, 0.37, 0.30), (0.35, 125, 0.37, 0.23), (0.60, 198, 0.36, 0.27),
    (0.81, 141, 0.38, 0.26), (0.89, 807, 0.83, 0.35), (0.92, 182, 0.42, 0.18),
    (0.90, 445, 0.67, 0.30), (1.06, 242, 0.56, 0.13), (1.09, 653, 0.83, 0.17),
)  # fmt: skip
ALPHA, Q = STATE_NAMES.index("alpha_rad"), STATE_NAMES.index("q_rads")


def altitude_for(mach: float, qbar_psf: float) -> float:
    """ISA pressure altitude (ft) at which Mach M gives qbar: p = qbar / (0.7 M^2)."""
    p = qbar_psf / (0.7 * mach * mach)
    h = np.linspace(-2000.0, 70000.0, 72001)
    return float(np.interp(-p, -pressure_psf(h), h))  # pressure falls with height


@dataclass(frozen=True)
class Condition:
    mach: float
    qbar_psf: float
    altitude_ft: float
    airspeed_fps: float
    state: np.ndarray  # the 1 g trim state (8,)


def trim_condition(
    sortie: Sortie, models: AeroModels, mach: float, qbar: float, weight: float
) -> Condition:
    """1 g trim at (Mach, qbar): alpha from the fitted lift model, stabilator from the trim fit."""
    h = altitude_for(mach, qbar)
    rho = float(density_slugft3(h))
    ac = sortie.settings.aircraft
    cl = weight / (qbar * ac.wing_area_ft2)
    alpha = float(models.lift.alpha(cl, mach))
    de = float(models.trim.de_rad(qbar))
    state = np.array([mach, rho, qbar, 0.0, 0.0, 0.0, alpha, de])
    return Condition(mach, qbar, h, math.sqrt(2.0 * qbar / rho), state)


def short_period(
    cm_alpha: float,
    dcm_dq: float,
    cz_alpha: float,
    c: Condition,
    weight: float,
    iyy: float,
    area: float,
    chord: float,
) -> tuple[float, float]:
    """(omega_sp Hz, zeta_sp) from the derivatives at condition c (module docstring)."""
    u, qbar = c.airspeed_fps, c.qbar_psf
    cm_q = dcm_dq * 2.0 * u / chord
    m_q = cm_q * qbar * area * chord**2 / (2.0 * iyy * u)
    m_alpha = qbar * area * chord * cm_alpha / iyy
    z_alpha = cz_alpha * qbar * area * G0_FPS2 / weight
    w2 = z_alpha * m_q / u - m_alpha
    if not w2 > 0:
        return math.nan, math.nan  # no oscillatory short period from these derivatives
    w = math.sqrt(w2)
    return w / (2.0 * math.pi), -(m_q + m_q / 3.0 + z_alpha / u) / (2.0 * w)


@dataclass(frozen=True)
class ShortPeriodCheck:
    rows: tuple[dict[str, float], ...]  # per historical point: history, GP, linear
    rmse: dict[str, float]  # omega_gp, omega_linear, zeta_gp, zeta_linear (over finite points)
    weight_lb: float
    iyy_slug_ft2: float

    def summary(self) -> dict[str, object]:
        return dataclasses.asdict(self)


def _rmse(pred: list[float], ref: list[float]) -> float:
    p, r = np.asarray(pred, float), np.asarray(ref, float)
    ok = np.isfinite(p)
    return float(np.sqrt(np.mean((p[ok] - r[ok]) ** 2))) if ok.any() else math.nan


def check_against_history(sortie: Sortie) -> ShortPeriodCheck:
    """omega_sp, zeta_sp at the 21 historical conditions from the GP and the linear models."""

    state = sortie.model.load()  # the GP fitted on every event, and the lift / trim models
    settings = sortie.settings
    ac = settings.aircraft
    data = event_data(sortie)
    x = np.vstack([d[3] for d in data])
    cm = np.concatenate([d[4] for d in data])
    tels = [telemetry(s) for s in sortie.slots() if s.recorded]
    cols = {k: np.concatenate([t[k] for t in tels]) for k in ("nz_g", "fuel_lb", "qbar_psf")}
    tanks = [k for k in ("fuel_left_lb", "fuel_right_lb") if all(k in t for t in tels)]
    cols.update({k: np.concatenate([t[k] for t in tels]) for k in tanks})
    weights = ac.zero_fuel_weight_lb + cols["fuel_lb"]
    cz = -cols["nz_g"] * weights / (cols["qbar_psf"] * ac.wing_area_ft2)
    # one mass state for all conditions, as the published check: the data's mean fuel
    weight = float(weights.mean())
    iyy = float(np.mean(inertia_at(ac, cols, len(weights)).iyy))
    cz_gp = GPBelief.fit(x, cz, _zero_mean(settings))
    lin_cm, lin_cz = LinearModel.fit(x, cm), LinearModel.fit(x, cz)
    rows = []
    for mach, qbar, w_hist, z_hist in HISTORY:
        c = trim_condition(sortie, state.models, mach, qbar, weight)
        g_cm, _ = posterior_gradient(state.belief, c.state[None, :], [ALPHA, Q])
        g_cz, _ = posterior_gradient(cz_gp, c.state[None, :], [ALPHA])
        args = (c, weight, iyy, ac.wing_area_ft2, ac.mean_chord_ft)
        w_gp, z_gp = short_period(float(g_cm[0, 0]), float(g_cm[0, 1]), float(g_cz[0, 0]), *args)
        w_li, z_li = short_period(
            lin_cm.coef[1 + ALPHA], lin_cm.coef[1 + Q], lin_cz.coef[1 + ALPHA], *args
        )
        rows.append({"mach": mach, "qbar_psf": qbar, "altitude_ft": c.altitude_ft,
                     "alpha_trim_deg": math.degrees(c.state[ALPHA]),
                     "omega_hz_history": w_hist, "zeta_history": z_hist,
                     "omega_hz_gp": w_gp, "zeta_gp": z_gp,
                     "omega_hz_linear": w_li, "zeta_linear": z_li})  # fmt: skip
    hist_w = [r["omega_hz_history"] for r in rows]
    hist_z = [r["zeta_history"] for r in rows]
    rmse = {
        "omega_hz_gp": _rmse([r["omega_hz_gp"] for r in rows], hist_w),
        "omega_hz_linear": _rmse([r["omega_hz_linear"] for r in rows], hist_w),
        "zeta_gp": _rmse([r["zeta_gp"] for r in rows], hist_z),
        "zeta_linear": _rmse([r["zeta_linear"] for r in rows], hist_z),
        "undefined_gp": float(sum(not math.isfinite(r["omega_hz_gp"]) for r in rows)),
        "undefined_linear": float(sum(not math.isfinite(r["omega_hz_linear"]) for r in rows)),
    }
    return ShortPeriodCheck(tuple(rows), rmse, weight, iyy)


def _zero_mean(settings: Settings) -> Settings:
    """The C_Z GP has no physics-based prior here: zero mean (the Morelli form with theta = 0)."""
    zero = MeanCoefficients("none (zero mean)", {f"t{i}": 0.0 for i in range(29, 39)})
    # and no Cm trend or Cm noise model (gp.trend, gp.noise_model): C_Z is not zero in trim
    gp = dataclasses.replace(
        settings.gp, trend="none", noise_model="constant", noise_floor_from_trend=False
    )
    return dataclasses.replace(settings, mean_coefficients=zero, gp=gp)


def write_figure(chk: ShortPeriodCheck, out: Path) -> Path:
    """omega_sp and zeta_sp against qbar: history, GP and linear model at the 21 conditions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    q = [r["qbar_psf"] for r in chk.rows]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), dpi=110)
    for ax, key, label in ((axes[0], "omega_hz", "ω_sp (Hz)"), (axes[1], "zeta", "ζ_sp")):
        ax.scatter(q, [r[f"{key}_history"] for r in chk.rows], c="k", marker="o", label="history")
        ax.scatter(q, [r[f"{key}_gp"] for r in chk.rows], c="tab:blue", marker="^",
                   label=f"GP (RMSE {chk.rmse[f'{key}_gp']:.3f})")  # fmt: skip
        ax.scatter(q, [r[f"{key}_linear"] for r in chk.rows], c="tab:orange", marker="s",
                   label=f"linear LS (RMSE {chk.rmse[f'{key}_linear']:.3f})")  # fmt: skip
        ax.set_xlabel("q̄ (psf)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("T-38 short period at the 21 historical (Mach, q̄) points, 1 g trim", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    path = Path(out) / "short_period.png"
    atomic_write_bytes(path, buf.getvalue())
    return path


def require_model(sortie: Sortie) -> None:
    if not sortie.has_model:
        raise SortieError(f"{sortie.path}: no model yet; run `ftplan fit-baseline {sortie.path}`")
