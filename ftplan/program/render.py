"""The program's status as text lines (the CLI prints them; rich markup)."""

from __future__ import annotations

from typing import Any


def _f(v: Any, spec: str = ".4f") -> str:
    return "—" if v is None else format(v, spec)


def render_status(st: dict[str, Any], bands: bool = False) -> list[str]:
    spec = st["spec"]
    cm = spec["cm_2sigma"]
    state = "[b]complete[/]: spec met" if st["complete"] else (
        "spec met" if st["spec_met"] else "spec not met")  # fmt: skip
    lines = [
        f"program [b]{st['program']}[/]: policy {st['policy']}, profile {st['profile']}, "
        f"{st['sorties_flown']} of at most {st['max_sorties']} sorties, "
        f"{st['fuel_lb']:.0f} lb; {state}",
        f"spec {spec['name']}: Cm 2σ {cm['statistic']} <= {cm['level']:g}; derivative bands "
        + ", ".join(f"{k} <= {v:g}" for k, v in spec["derivatives"].items() if v is not None),
        "",
        "burn-down (before each planned card, and at each sortie's end)",
        "  sortie  card  cum fuel lb   n    Cm 2σ   met   true RMSE  2σ cover",
    ]
    for p in st["burn_down"]:
        card = "end" if p["before_card"] is None else f"{p['before_card']:02d}"
        lines.append(
            f"  {p['sortie']:>6}  {card:>4}  {p['cum_fuel_lb']:11.0f}  {p['n_train']:5d}  "
            f"{p['cm_2sigma']:.4f}  {'yes' if p['met'] else 'no ':>3}   {_f(p['true_rmse']):>9}"
            f"  {_f(p['coverage_2sigma'], '.3f'):>8}"
        )
    lines += ["", "sorties"]
    for r in st["sorties"]:
        end = (r["end"] or {}).get("reason", "count" if r["phase"] == "done" else "—")
        lines.append(
            f"  {r['sortie']}  {r['phase']:<12} {len(r['cards'])} cards  {r['fuel_lb']:.0f} lb  "
            f"ended: {end}  next: {r['next_command']}"
        )
        lines += [f"      {c['index']:02d} {c['kind']:<8} {c['card']}  ({c['state']})"
                  for c in r["cards"]]  # fmt: skip
    lines += ["", "test points per Mach (planned; flown incl. baseline; met on the newest model)",
              "  Mach  planned  flown  met   Cm 2σ   Cm_α 2σ  Cm_δe 2σ  Cm_q̂ 2σ"]  # fmt: skip
    for t in st["test_points"]:
        d = t["derivatives_2sigma"] or {}
        met = "—" if t["met"] is None else ("yes" if t["met"] else "no")
        lines.append(
            f"  {t['mach']:.2f}  {t['planned']:7d}  {t['flown']:5d}  {met:>3}  "
            f"{_f(t['cm_2sigma'])}  {_f(d.get('cm_alpha'), '8.3f')}  {_f(d.get('cm_de'), '8.3f')}"
            f"  {_f(d.get('cm_qhat'), '7.2f')}"
        )
    if bands:
        lines += ["", "derivative bands at each sortie's end (mean ± 2σ; truth on the stand-in)"]
        for r in st["sorties"]:
            if r["derivatives"] is None:
                continue
            lines.append(f"  sortie {r['sortie']}")
            for row in r["derivatives"]["rows"]:
                parts = []
                for k in ("cm_alpha", "cm_de", "cm_qhat"):
                    t = row.get(f"{k}_true")
                    parts.append(f"{k} {row[k]:+.3f}±{2 * row[k + '_sd']:.3f}"
                                 + ("" if t is None else f" (true {t:+.3f})"))  # fmt: skip
                lines.append(f"    M{row['mach']:.2f}  " + "  ".join(parts))
    lines += ["", f"next: [b]{st['next_command']}[/]"]
    return lines
