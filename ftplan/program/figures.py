"""The program's figures: the burn-down (the spec's Cm statistic and, on the stand-in, the
true RMSE against cumulative fuel) and the derivative bands at each sortie's end."""

from __future__ import annotations

from pathlib import Path
from typing import Any

BANDS = (("cm_alpha", "Cm_α, 1/rad"), ("cm_de", "Cm_δe, 1/rad"), ("cm_qhat", "Cm_q̂"))


def write_figures(st: dict[str, Any], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    cm = st["spec"]["cm_2sigma"]
    pts = st["burn_down"]
    fig, ax = plt.subplots(figsize=(7, 4))
    for name in dict.fromkeys(p["sortie"] for p in pts):
        ps = [p for p in pts if p["sortie"] == name]
        x = [p["cum_fuel_lb"] for p in ps]
        ax.plot(x, [p["cm_2sigma"] for p in ps], "o-", ms=3, label=f"sortie {name}: Cm 2σ")
        rm = [(p["cum_fuel_lb"], p["true_rmse"]) for p in ps if p["true_rmse"] is not None]
        if rm:
            ax.plot(*zip(*rm, strict=True), "x:", ms=4, color=ax.lines[-1].get_color())
    ax.axhline(cm["level"], color="k", lw=1, label=f"spec: Cm 2σ {cm['statistic']} level")
    ax.axhline(cm["level"] / 2, color="k", lw=1, ls="--", label="half the level (true RMSE)")
    ax.set_xlabel("cumulative fuel, lb")
    ax.set_ylabel(f"Cm 2σ ({cm['statistic']}, reachable grid); x: true RMSE")
    ax.set_ylim(bottom=0)
    ax.set_title(f"program {Path(st['program']).name}: burn-down ({st['policy']})")
    ax.legend(fontsize=7)
    fig.tight_layout()
    written.append(out / "burn_down.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    rows = [r for r in st["sorties"] if r["derivatives"] is not None]
    if rows:
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
        bands = st["spec"]["derivatives"]
        for ax, (key, label) in zip(axes, BANDS, strict=True):
            for i, r in enumerate(rows):
                d = r["derivatives"]["rows"]
                m = [x["mach"] + 0.008 * (i - len(rows) / 2) for x in d]
                ax.errorbar(m, [x[key] for x in d], yerr=[2 * x[key + "_sd"] for x in d],
                            fmt="o", ms=3, capsize=2, label=f"sortie {r['sortie']}")  # fmt: skip
            true = [(x["mach"], x[key + "_true"]) for x in rows[-1]["derivatives"]["rows"]
                    if x.get(key + "_true") is not None]  # fmt: skip
            if true:
                ax.plot(*zip(*true, strict=True), "k_", ms=12, mew=2, label="truth")
            title = label if bands.get(key) is None else f"{label} (band ±{bands[key]:g})"
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("Mach")
        axes[0].legend(fontsize=7)
        fig.suptitle("derivatives ± 2σ at each sortie's end, 1 g trim line", fontsize=10)
        fig.tight_layout()
        written.append(out / "derivative_bands.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written
