"""Terminal rendering of a report: the per-maneuver table of one sortie, the Table-III-style
policy table, the Welch-test table and the ASCII cumulative-dU plot."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rich.markup import escape
from rich.table import Table

from ftplan.evaluation.metrics import SortieMetrics
from ftplan.presentation import number
from ftplan.report.summary import LOWER_IS_BETTER, METRICS, POLICY_NAMES, group_name


def _fmt(x: float | None, spec: str = ".3f") -> str:
    return number(x, spec)


def sortie_table(m: SortieMetrics) -> Table:
    """Per-maneuver table of one sortie: baseline rows, then the planner maneuvers."""
    t = Table(
        title=f"{m.name} — {POLICY_NAMES.get(m.policy, m.policy)} ({m.source}, profile {m.profile})"
    )
    for col, just in (
        ("#", "right"),
        ("card", "left"),
        ("fuel lb", "right"),
        ("pred. fuel", "right"),
        ("ΔU", "right"),
        ("cum ΔU", "right"),
        ("ΔU/fuel ×1e-4", "right"),
        ("Nz RMS g", "right"),
        ("true RMSE", "right"),
        ("2σ cov.", "right"),
        ("held-out RMSE", "right"),
    ):
        t.add_column(col, justify=just, no_wrap=col == "card")  # type: ignore[arg-type]

    def cov(j: int) -> str:
        c = m.calibration[j] if j < len(m.calibration) else None
        return _fmt(None if c is None else c.get("coverage_2sigma"), ".2f")

    def held(j: int) -> str:
        h = m.heldout[j] if j < len(m.heldout) else None
        return _fmt(None if h is None else h.get("rmse"), ".4f")

    for i, d in enumerate(m.baseline, start=1):
        t.add_row(
            str(i),
            f"[dim]B[/] {d.maneuver.label()}",
            _fmt(d.fuel_since_previous_lb, ".0f"),
            "—",
            "—",
            "—",
            "—",
            _fmt(d.nz_rms_error_g),
            "—",
            "—",
            "—",
        )
    nb = len(m.baseline)
    t.add_row(
        "",
        "[dim]U_0 after baseline[/]",
        "",
        "",
        _fmt(m.u0, ".3e"),
        "",
        "",
        "",
        _fmt(m.true_rmse[0] if m.true_rmse else None, ".4f"),
        cov(0),
        "",
    )
    du, cum = m.du, m.cum_du
    for j in range(m.k):
        t.add_row(
            str(nb + j + 1),
            m.labels[j],
            _fmt(m.fuel[j], ".0f"),
            _fmt(m.predicted_fuel[j] if j < len(m.predicted_fuel) else None, ".0f"),
            _fmt(du[j]),
            _fmt(cum[j]),
            _fmt(du[j] / m.fuel[j] * 1e4 if m.fuel[j] > 0 else None, ".2f"),
            _fmt(m.tracking_rms_g[j]),
            _fmt(m.true_rmse[j + 1], ".4f"),
            cov(j + 1),
            held(j),
        )
    t.add_section()
    t.add_row(
        "",
        "[b]total[/]",
        _fmt(m.fuel_lb, ".0f"),
        _fmt(m.predicted_fuel_lb, ".0f"),
        _fmt(m.du_tot),
        "",
        _fmt(m.du_per_fuel * 1e4, ".2f"),
        "",
        _fmt(m.final_true_rmse, ".4f"),
        cov(m.k) if m.calibration else "—",
        "",
    )
    return t


def _pm(mu: float | None, sd: float | None, spec: str, scale: float = 1.0) -> str:
    if mu is None:
        return "—"
    s = format(mu * scale, spec)
    return s + (" ± " + format(sd * scale, spec) if sd is not None else "")


def policy_table(summary: dict[str, Any]) -> Table:
    """Table III layout: mean ± sd per policy."""
    t = Table(
        title="Sortie uncertainty reduction and fuel (mean ± sd)",
        caption="fuel: burned over the planner maneuvers incl. transitions (telemetry); "
        "pred. fuel: the planner's own estimate for the same cards; 2σ cov.: fraction of the "
        "grid with |μ − true Cm| ≤ 2σ after the baseline → at the end; RMSE end/base: true "
        "RMSE at the end over after the baseline",
    )
    cols = (
        "method",
        "n",
        "ΔU_tot",
        "ΔU/fuel (×10⁻⁴)",
        "fuel (lb)",
        "pred. fuel",
        "true RMSE",
        "RMSE all grid",
        "RMSE red./fuel (×10⁻⁶)",
        "cards",
        "distinct",
        "2σ cov.",
        "RMSE end/base",
    )
    for col in cols:
        t.add_column(col, justify="left" if col == "method" else "right")
    for p, r in summary["policies"].items():
        cb, ce = r.get("coverage_base_mean"), r.get("coverage_end_mean")
        t.add_row(
            escape(group_name(p)),  # "MCTS-wIVR [ftplan]" is not rich markup
            str(r["n"]),
            _pm(r["dU_tot_mean"], r["dU_tot_sd"], ".3f"),
            _pm(r["dU_per_fuel_mean"], r["dU_per_fuel_sd"], ".2f", 1e4),
            _pm(r["fuel_mean"], r["fuel_sd"], ".0f"),
            _pm(r.get("predicted_fuel_mean"), r.get("predicted_fuel_sd"), ".0f"),
            _pm(r["true_rmse_mean"], r["true_rmse_sd"], ".4f"),
            _pm(r.get("true_rmse_all_mean"), r.get("true_rmse_all_sd"), ".4f"),
            _pm(r.get("rmse_reduction_per_lb_mean"), r.get("rmse_reduction_per_lb_sd"), ".2f", 1e6),
            _pm(r.get("cards_mean"), r.get("cards_sd"), ".1f"),
            _pm(r.get("distinct_cards_mean"), r.get("distinct_cards_sd"), ".1f"),
            "—" if cb is None or ce is None else f"{cb:.2f} → {ce:.2f}",
            _pm(r.get("true_rmse_ratio_mean"), r.get("true_rmse_ratio_sd"), ".2f"),
        )
    return t


def equal_fuel_table(summary: dict[str, Any]) -> Table:
    """The per-lb metrics at the common fuel F of each setting (the least planner fuel any
    of its sorties burned): every policy judged on the same fuel, whatever ended its sortie."""
    t = Table(
        title="At equal fuel (mean ± sd)",
        caption="F: the least planner fuel any sortie of the setting burned; ΔU(F), RMSE(F): "
        "after the last card finished within F lb; per lb = divided by F",
    )
    for col in ("method", "F (lb)", "ΔU(F)/F (×10⁻⁴)", "RMSE red.(F)/F (×10⁻⁶)"):
        t.add_column(col, justify="left" if col == "method" else "right")
    for p, r in summary["policies"].items():
        f = r.get("common_fuel_lb")
        t.add_row(
            escape(group_name(p)),
            "—" if f is None else f"{f:.0f}",
            _pm(r.get("dU_per_fuel_at_common_mean"), r.get("dU_per_fuel_at_common_sd"), ".2f", 1e4),
            _pm(
                r.get("rmse_reduction_per_lb_at_common_mean"),
                r.get("rmse_reduction_per_lb_at_common_sd"),
                ".2f",
                1e6,
            ),
        )
    return t


def welch_table(summary: dict[str, Any]) -> Table:
    """The directional tests: for each metric and pair, a = the policy with the larger mean
    (all ordered pairs are in the JSON)."""
    t = Table(title="One-sided Welch t-tests, H1: mean(a) > mean(b)")
    t.add_column("metric")
    for col in ("a > b", "t", "df", "p"):
        t.add_column(col, justify="right")
    key = {
        "dU_tot": "dU_tot",
        "dU_per_fuel": "dU_per_fuel",
        "fuel_lb": "fuel",
        "true_rmse": "true_rmse",
        "rmse_reduction_per_lb": "rmse_reduction_per_lb",
        "coverage_end": "coverage_end",
        "dU_per_fuel_at_common": "dU_per_fuel_at_common",
        "rmse_reduction_per_lb_at_common": "rmse_reduction_per_lb_at_common",
    }
    pols = summary["policies"]
    for w in sorted(summary["welch"], key=lambda w: METRICS.index(w["metric"])):
        ma = pols[w["a"]].get(f"{key[w['metric']]}_mean")
        mb = pols[w["b"]].get(f"{key[w['metric']]}_mean")
        if ma is None or mb is None or ma < mb or (ma == mb and w["a"] > w["b"]):
            continue
        p = w["p"]
        mark = "" if p is None else (" *" if p < 0.05 else "")
        t.add_row(
            w["metric"],
            f"{w['a']} > {w['b']}",
            _fmt(w["t"], ".2f"),
            _fmt(w["df"], ".1f"),
            (_fmt(p, ".1e") if p is not None and p < 1e-3 else _fmt(p, ".4f")) + mark,
        )
    t.caption = f"* p < 0.05; {' and '.join(LOWER_IS_BETTER)}: lower is better"
    return t


def cumulative_ascii(summary: dict[str, Any], width: int = 56, height: int = 12) -> str:
    """Terminal rendering of mean cumulative dU vs maneuver index (letters = policies, : = ±1σ)."""
    curves = {p: (r["cum_dU_mean"], r["cum_dU_sd"]) for p, r in summary["policies"].items()}
    k = max((len(c[0]) for c in curves.values()), default=0)
    if k == 0:
        return "(no planner maneuvers yet)"
    vals = [
        v
        for mu, sd in curves.values()
        for i, v in enumerate(mu)
        if v is not None
        for v in (v, v + (sd[i] or 0.0), v - (sd[i] or 0.0))
    ]
    lo, hi = min(0.0, *vals), max(vals) if vals else 1.0
    hi = hi if hi > lo else lo + 1.0
    grid = [[" "] * width for _ in range(height)]

    def cell(j: int, v: float) -> tuple[int, int]:
        x = 0 if k == 1 else round(j * (width - 1) / (k - 1))
        y = height - 1 - round((v - lo) / (hi - lo) * (height - 1))
        return x, min(max(y, 0), height - 1)

    for mu, sd in curves.values():
        for j, v in enumerate(mu):
            if v is None or not sd[j]:
                continue
            x, y_top = cell(j, v + sd[j])
            _, y_bot = cell(j, v - sd[j])
            for y in range(y_top, y_bot + 1):
                if grid[y][x] == " ":
                    grid[y][x] = ":"
    marks = _marks(curves)
    letters = set(marks.values())
    for p, (mu, _) in curves.items():
        mark = marks[p]
        for j, v in enumerate(mu):
            if v is not None:
                x, y = cell(j, v)
                # two policies on one cell (e.g. identical curves) show as '*'
                grid[y][x] = "*" if grid[y][x] in letters - {mark} else mark
    lines = [f"cumulative ΔU vs planner maneuver (±1σ as ':'), {lo:.3f} to {hi:.3f}"]
    for r, row in enumerate(grid):
        label = f"{hi:7.3f} |" if r == 0 else (f"{lo:7.3f} |" if r == height - 1 else "        |")
        lines.append(label + "".join(row))
    lines.append("        +" + "-" * width)
    lines.append("         k=1" + " " * (width - 8) + f"k={k}")
    lines.append(
        "         "
        + "  ".join(f"{marks[p]} = {group_name(p)}" for p in curves)
        + "  * = overlapping"
    )
    return "\n".join(lines)


def _marks(groups: Iterable[str]) -> dict[str, str]:
    """One letter per group: the policy's initial, upper case for the first setting."""
    profiles: list[str] = []
    out = {}
    for g in groups:
        profile, _, policy = g.rpartition("/")
        if profile not in profiles:
            profiles.append(profile)
        out[g] = policy[0].upper() if profiles.index(profile) == 0 else policy[0].lower()
    return out
