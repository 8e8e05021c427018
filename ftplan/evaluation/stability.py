"""Stability and control derivatives with 2-sigma bands along the 1 g trim line.

At every Mach of the evaluation grid (reference altitude, ISA): C_L = W / (qbar S) at 1 g, alpha
from the fitted lift model's exact inverse, de from the fitted trim model, P = Q = R = 0. There
the closed-form derivative posterior (ftplan.belief.derivatives) gives Cm_alpha (per rad),
Cm_de (per rad) and Cm_qhat = dCm/dQ * 2V / cbar (qhat = Q cbar / 2V, dimensionless), and the
static margin -Cm_alpha / CL_alpha (fraction of cbar) with the fitted lift slope, which is
treated as known (its fit uncertainty is far below the GP's). W = zero-fuel weight + the
configured sortie-start fuel, the weight the planner synthesizes candidates with.

On a stand-in sortie the truth is computed beside it (ftplan.sim.truth.true_cm_gradient).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from rich.markup import escape
from rich.table import Table

from ftplan.belief.derivatives import posterior_gradient
from ftplan.belief.trend import trend_coefficients
from ftplan.core.atmosphere import DEG, density_slugft3, dynamic_pressure_psf
from ftplan.core.errors import SortieError
from ftplan.core.threads import one_blas_thread
from ftplan.sortie.discover import find_sorties
from ftplan.sortie.folder import Sortie

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import Settings
    from ftplan.sim.truths import Truth
    from ftplan.sortie.folder import Sortie

DIMS = ("alpha_rad", "de_rad", "q_rads")
# (key, label, unit) of each reported quantity, in table and figure order
QUANTITIES = (
    ("cm_alpha", "Cm_α", "1/rad"),
    ("cm_de", "Cm_δe", "1/rad"),
    ("cm_qhat", "Cm_q̂", "—"),
    ("static_margin", "static margin", "c̄"),
)


def trim_line(settings: Settings, models: AeroModels) -> np.ndarray:
    """1 g trim states (n_mach, 8) at the evaluation grid's Mach numbers."""
    ac, h = settings.aircraft, settings.flight.reference_altitude_ft
    weight = ac.zero_fuel_weight_lb + settings.flight.initial_fuel_lb
    rho = float(density_slugft3(h))
    rows = []
    for mach in settings.evaluation_grid.mach.values():
        qbar = float(dynamic_pressure_psf(mach, h))
        alpha = float(models.lift.alpha(weight / (qbar * ac.wing_area_ft2), mach))
        rows.append((mach, rho, qbar, 0.0, 0.0, 0.0, alpha, float(models.trim.de_rad(qbar))))
    return np.array(rows, dtype=float)


def qhat_factor(states: np.ndarray, chord_ft: float) -> np.ndarray:
    """dQ/dqhat = 2V / cbar with V = sqrt(2 qbar / rho), as in the Morelli mean."""
    return 2.0 * np.sqrt(2.0 * states[:, 2] / states[:, 1]) / chord_ft


def derivative_table(
    belief: GPBelief,
    models: AeroModels,
    settings: Settings,
    truth: Truth | None = None,
) -> dict[str, Any]:
    """Rows per Mach: trim state, mean and sigma of each quantity, and the truth's if given
    (the stand-in's aerodynamics the sortie flew, ftplan.sim.truths)."""
    states = trim_line(settings, models)
    mean, var = posterior_gradient(belief, states, DIMS)
    sd = np.sqrt(var)
    qf = qhat_factor(states, settings.aircraft.mean_chord_ft)
    cla = np.asarray(models.lift.slope(states[:, 0]), float)
    est = {
        "cm_alpha": (mean[:, 0], sd[:, 0]),
        "cm_de": (mean[:, 1], sd[:, 1]),
        "cm_qhat": (mean[:, 2] * qf, sd[:, 2] * qf),
        "static_margin": (-mean[:, 0] / cla, sd[:, 0] / cla),
    }
    true = None
    if truth is not None:
        from ftplan.sim.truth import true_cm_gradient  # JSBSim only for stand-in sorties

        g = true_cm_gradient(states, settings, DIMS, truth)
        true = {
            "cm_alpha": g[:, 0],
            "cm_de": g[:, 1],
            "cm_qhat": g[:, 2] * qf,
            "static_margin": -g[:, 0] / cla,
        }
    rows = []
    for i, st in enumerate(states):
        row: dict[str, Any] = {
            "mach": float(st[0]),
            "alpha_deg": float(st[6] / DEG),
            "de_deg": float(st[7] / DEG),
            "qbar_psf": float(st[2]),
            "cl_alpha": float(cla[i]),
        }
        for key, _, _ in QUANTITIES:
            row[key] = float(est[key][0][i])
            row[f"{key}_sd"] = float(est[key][1][i])
            row[f"{key}_true"] = None if true is None else float(true[key][i])
        rows.append(row)
    coverage = None
    if true is not None:  # how often the truth lies inside the band: the band's honesty
        coverage = {
            key: int(np.sum(np.abs(est[key][0] - true[key]) <= 2.0 * est[key][1]))
            for key, _, _ in QUANTITIES
        }
    return {
        "coverage_2sigma": coverage,
        "condition": "1 g trim, "
        f"{settings.flight.reference_altitude_ft:.0f} ft, "
        f"W = {settings.aircraft.zero_fuel_weight_lb + settings.flight.initial_fuel_lb:.0f} lb",
        "band": "2 sigma",
        "units": {key: unit for key, _, unit in QUANTITIES},
        "rows": rows,
    }


def derivatives_for(paths: list[Path], skipped: list[str]) -> list[dict[str, Any]]:
    """sortie_derivatives of every sortie in paths (folders or folders of sorties, as for
    `report`); a sortie inside a folder of sorties that has no model yet is named in skipped."""

    out = []
    with one_blas_thread():  # one ~10^3 Cholesky per sortie: threads only thrash
        for p, direct in find_sorties(paths):
            try:
                out.append(sortie_derivatives(Sortie.load(p)))
            except SortieError as e:
                if direct:
                    raise
                skipped.append(f"{p.name}: {e}")
    return out


def sortie_derivatives(sortie: Sortie) -> dict[str, Any]:
    """derivative_table for a fitted sortie's current model (truth on stand-in sorties)."""

    state = sortie.model.load()
    # fit-baseline stores the grid truth only when every maneuver was flown on the stand-in
    truth = None
    if state.true_cm is not None:
        from ftplan.sim.truths import sortie_truth  # JSBSim only for stand-in sorties

        truth = sortie_truth(sortie)
    out = {
        "sortie": sortie.path.name,
        **derivative_table(state.belief, state.models, sortie.settings, truth=truth),
    }
    coef = trend_coefficients(state.belief)  # the trend's own posterior (belief/trend.py)
    return {**out, "trend_coefficients": coef} if coef is not None else out


# --------------------------------------------------------------------------- rendering


def _pm2(mu: float, sd: float, spec: str) -> str:
    return f"{format(mu, spec)}±{format(2.0 * sd, spec)}"


def render_table(d: dict[str, Any]) -> Table:
    """Per-Mach table: mean ± 2σ, truth in brackets where known."""
    t = Table(
        title=escape(
            f"{d['sortie']}: stability derivatives at {d['condition']} (mean ± 2σ [truth])"
        )
    )
    for col in ("Mach", "α°", "δe°"):
        t.add_column(col, justify="right")
    for _, label, unit in QUANTITIES:
        t.add_column(f"{label} ({unit})", justify="right", no_wrap=True)
    for r in d["rows"]:
        cells = [f"{r['mach']:.2f}", f"{r['alpha_deg']:.2f}", f"{r['de_deg']:.2f}"]
        for key, _, _ in QUANTITIES:
            spec = ".3f" if key != "cm_qhat" else ".2f"
            s = _pm2(r[key], r[f"{key}_sd"], spec)
            if r[f"{key}_true"] is not None:
                s += f" [{format(r[f'{key}_true'], spec)}]"
            cells.append(escape(s))
        t.add_row(*cells)
    t.caption = "static margin = −Cm_α / CL_α with the fitted lift slope (fraction of c̄)"
    if d.get("coverage_2sigma"):
        n = len(d["rows"])
        t.caption += "; truth inside ±2σ: " + ", ".join(
            f"{label} {d['coverage_2sigma'][key]}/{n}" for key, label, _ in QUANTITIES
        )
    return t


def write_derivative_figures(d: dict[str, Any], out: str | Path) -> list[Path]:
    """derivatives_<sortie>.png/.svg: one panel per quantity against Mach, 2σ band, truth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = d["rows"]
    mach = np.array([r["mach"] for r in rows])
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.4), sharex=True, constrained_layout=True)
    for ax, (key, label, unit) in zip(axes.flat, QUANTITIES, strict=True):
        mu = np.array([r[key] for r in rows])
        sd = np.array([r[f"{key}_sd"] for r in rows])
        ax.fill_between(mach, mu - 2 * sd, mu + 2 * sd, alpha=0.25, label="GP ±2σ", lw=0)
        ax.plot(mach, mu, "o-", label="GP posterior mean")
        true = [r[f"{key}_true"] for r in rows]
        if all(v is not None for v in true):
            ax.plot(mach, true, "ks--", ms=4, label="stand-in truth")
        if key == "static_margin":
            ax.axhline(0.0, color="grey", lw=0.8)
        ax.set_title(label)
        ax.set_ylabel("dimensionless" if unit == "—" else unit)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("Mach")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(f"{d['sortie']}: derivatives at {d['condition']}", fontsize=10)
    stem = f"derivatives_{d['sortie']}"
    paths = [out / f"{stem}.png", out / f"{stem}.svg"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths
