"""Report figures (matplotlib, Agg backend): cumulative dU per maneuver and true RMSE / U
against fuel, ±1σ bands across sorties, as PNG and SVG."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from ftplan.report.summary import group_name


def write_figures(summary: dict[str, Any], out: str | Path) -> list[Path]:
    """cumulative_dU.png and .svg: mean cumulative dU per policy with ±1σ bands (Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    many = len(summary["policies"]) > 6  # e.g. a truth zoo: the legend beside the axes
    fig, ax = plt.subplots(figsize=(10.0 if many else 6.4, 4.0), constrained_layout=True)
    # distinct line styles and markers so identical curves (e.g. MCTS = greedy) stay visible
    styles = itertools.cycle([("-", "o", 7), ("--", "s", 5), (":", "^", 5)])
    for p, r in summary["policies"].items():
        ls, marker, size = next(styles)
        mu = np.array([np.nan if v is None else v for v in r["cum_dU_mean"]])
        sd = np.array([0.0 if v is None else v for v in r["cum_dU_sd"]])
        if mu.size == 0:
            continue
        k = np.arange(1, mu.size + 1)
        (line,) = ax.plot(k, mu, ls, marker=marker, ms=size, label=f"{group_name(p)} (n={r['n']})")
        ax.fill_between(k, mu - sd, mu + sd, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set_xlabel("planner maneuver index k")
    ax.set_ylabel(r"cumulative $\sum_{i\leq k} \Delta U_i$")
    ax.set_title("Cumulative uncertainty reduction (±1σ across sorties)")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:  # nothing planned yet: no curves, no warning
        if many:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
        else:
            ax.legend()
    paths = [out / "cumulative_dU.png", out / "cumulative_dU.svg"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths + _fuel_figure(summary, out, plt)


_POLICY_STYLE = {  # one colour and line style per policy in every panel
    "mcts": ("C0", "-"),
    "lookahead": ("C1", "--"),
    "greedy": ("C2", ":"),
    "fixed": ("C3", "-."),
}


def _fuel_figure(summary: dict[str, Any], out: Path, plt: Any) -> list[Path]:
    """rmse_vs_fuel.png and .svg: true RMSE and U/U_0 against fuel burned on planner cards,
    one line per policy with ±1σ bands across sorties; one row of panels per setting (profile
    and fuel budget) when the report spans several, so each has its own scale."""
    rows: dict[str, list[tuple[str, dict[str, Any]]]] = {}
    for g, r in summary["policies"].items():
        if r.get("fuel_axis"):
            setting, _, policy = g.rpartition("/")
            rows.setdefault(setting, []).append((policy, r))
    n = max(len(rows), 1)
    fig, axes = plt.subplots(
        n, 2, figsize=(11.0, 3.4 * n + 0.6), constrained_layout=True, squeeze=False
    )
    others = itertools.cycle([(f"C{i}", ls) for i in range(4, 10) for ls in ("-", "--")])
    for (setting, groups), (ax_r, ax_u) in zip(rows.items(), axes, strict=False):
        for policy, r in groups:
            colour, ls = _POLICY_STYLE.get(policy) or next(others)
            fuel = np.asarray(r["fuel_axis"], float)
            for ax, key in ((ax_r, "rmse_vs_fuel"), (ax_u, "U_vs_fuel")):
                vals = r.get(f"{key}_mean") or []
                if not vals:
                    continue
                mu = np.array([np.nan if v is None else v for v in vals])
                sd = np.array([0.0 if v is None else v for v in r[f"{key}_sd"]])
                label = f"{group_name(policy)} (n={r['n']})"
                ax.plot(fuel, mu, ls, color=colour, label=label)
                ax.fill_between(fuel, mu - sd, mu + sd, color=colour, alpha=0.15, lw=0)
        where = f" — {setting}" if setting else ""
        ax_r.set_title(f"True RMSE against fuel (±1σ){where}")
        ax_u.set_title(f"Uncertainty against fuel (±1σ){where}")
        ax_u.legend(fontsize=8)
    for ax_r, ax_u in axes:
        ax_r.set_ylabel("true RMSE of the GP mean on the grid")
        ax_u.set_ylabel(r"$U / U_0$")
        for ax in (ax_r, ax_u):
            ax.set_xlabel("fuel burned on planner cards (lb, telemetry)")
            ax.grid(alpha=0.3)
    paths = [out / "rmse_vs_fuel.png", out / "rmse_vs_fuel.svg"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths
