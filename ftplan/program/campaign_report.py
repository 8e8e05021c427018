"""The report of a program campaign: one entry per program (from `program status`, the same
numbers), fuel-to-spec and sorties-to-spec per policy, one-sided Welch tests between the
policies (evaluation/metrics.welch_greater, the sortie campaign's test) and the burn-down
per policy as a figure.

A program that did not meet the spec is censored: its fuel-to-spec and sorties-to-spec are not
known, only that they exceed what it flew. The tests count it with its total fuel and its
sorties flown (a lower bound, which favours that policy) and every row says how many of each
side were censored; the policy table gives the number that met the spec beside the means. For
H1: mean(a) > mean(b), a censored a only understates a (the test is conservative), a censored b
understates b and can make b look cheaper than it is: such a row is flagged not conservative
(`conservative: false`, `b censored` in the text), and is no evidence that b needs less. A
program whose task failed is listed with its failure and left out of the means and the tests.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ftplan.core.fileio import atomic_write_text
from ftplan.evaluation.metrics import mean_sd, welch_greater
from ftplan.program.folder import Program
from ftplan.program.progress import program_status

METRICS = ("fuel_to_spec_lb", "sorties_to_spec")


def _num(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def program_entry(path: Path, failure: str | None = None) -> dict[str, Any]:
    """One program's row: `program status --json`'s numbers, and where it met the spec."""
    st = program_status(Program.load(path))
    met_at = next((p for p in st["burn_down"] if p["met"]), None)
    done = [r for r in st["sorties"] if r["phase"] == "done"]
    last = st["sorties"][-1] if st["sorties"] else {}
    end = st["burn_down"][-1] if st["burn_down"] else {}
    return {
        "name": path.name,
        "policy": st["policy"],
        "profile": st["profile"],
        "truth": st["truth"],
        "seed": st["seed"],
        "spec_met": st["spec_met"],
        "complete": st["complete"],
        "sorties": len(done),
        # censored (not met): the sorties flown and the fuel burned, lower bounds
        "sorties_to_spec": int(met_at["sortie"]) if met_at else len(done),
        "fuel_lb": met_at["cum_fuel_lb"] if met_at else st["fuel_lb"],
        "fuel_total_lb": st["fuel_lb"],
        "censored": met_at is None,
        "cm_2sigma": end.get("cm_2sigma"),
        "true_rmse": last.get("true_rmse"),
        "coverage_2sigma": last.get("coverage_2sigma"),
        "spec_level": st["spec"]["cm_2sigma"]["level"],
        "burn_down": [
            {
                k: p[k]
                for k in (
                    "sortie",
                    "before_card",
                    "n_train",
                    "cum_fuel_lb",
                    "cm_2sigma",
                    "met",
                    "true_rmse",
                    "coverage_2sigma",
                )
            }
            for p in st["burn_down"]
        ],  # fmt: skip
        "folder": str(path),
        "failure": failure,
    }


def _group(e: dict[str, Any]) -> str:
    return e["profile"] if e["truth"] == "nominal" else f"{e['profile']}/{e['truth']}"


def summarize(entries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per (group, policy) means, and every ordered pair's Welch tests within a group."""
    cells: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for e in entries:
        cells.setdefault((_group(e), e["policy"]), []).append(e)
    policies = {}
    for (group, pol), es in cells.items():
        row: dict[str, Any] = {"group": group, "policy": pol, "n": len(es),
                               "n_met": sum(1 for e in es if e["spec_met"])}  # fmt: skip
        for key in ("fuel_lb", "sorties_to_spec", "true_rmse", "coverage_2sigma", "cm_2sigma"):
            mu, sd = mean_sd([e[key] for e in es])
            row[f"{key}_mean"], row[f"{key}_sd"] = _num(mu), _num(sd)
        policies[f"{group}/{pol}"] = row
    welch = []
    for (ka, ea), (kb, eb) in itertools.permutations(cells.items(), 2):
        if ka[0] != kb[0]:  # across profiles and truths only the same cell is not compared
            continue
        for metric in METRICS:
            field = "fuel_lb" if metric == "fuel_to_spec_lb" else "sorties_to_spec"
            res = welch_greater([e[field] for e in ea], [e[field] for e in eb])
            welch.append({
                "group": ka[0], "a": ka[1], "b": kb[1], "metric": metric,
                "t": _num(res.t), "df": _num(res.df), "p": _num(res.p),
                "n_a": len(ea), "n_b": len(eb),
                "censored_a": sum(1 for e in ea if e["censored"]),
                "censored_b": sum(1 for e in eb if e["censored"]),
                "conservative": not any(e["censored"] for e in eb),
            })  # fmt: skip
    return {"policies": policies, "welch": welch}


def _f(v: Any, spec: str) -> str:
    """v formatted, or a dash as wide as the spec asks."""
    width = int("".join(itertools.takewhile(str.isdigit, spec.lstrip("<>"))) or 0)
    return "—".rjust(width) if v is None else format(v, spec)


def report_text(entries: Sequence[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    lines = [
        "programs (fuel/sorties to spec; ≥: spec not met, the total flown, a lower bound)",
        "  program                      met  sorties  to spec  fuel lb   Cm 2σ   "
        "true RMSE  2σ cover",
    ]
    for e in entries:
        ge = "≥" if e["censored"] else " "
        lines.append(
            f"  {e['name']:<28} {'yes' if e['spec_met'] else 'no ':>3}  {e['sorties']:7d}  "
            f"{ge}{e['sorties_to_spec']:6d}  {ge}{e['fuel_lb']:7.0f}  {_f(e['cm_2sigma'], '.4f')}"
            f"  {_f(e['true_rmse'], '9.4f')}  {_f(e['coverage_2sigma'], '8.3f')}"
            + (f"  FAILED: {e['failure']}" if e["failure"] else "")
        )
    lines += ["", "per policy (mean ± sd over programs; censored programs at their totals)",
              "  group/policy              n  met  fuel to spec lb   sorties to spec  "
              "true RMSE  2σ cover"]  # fmt: skip
    for key, r in summary["policies"].items():
        lines.append(
            f"  {key:<24} {r['n']:2d}  {r['n_met']:3d}  {_f(r['fuel_lb_mean'], '7.0f')} ± "
            f"{_f(r['fuel_lb_sd'], '<6.0f')}  {_f(r['sorties_to_spec_mean'], '5.2f')} ± "
            f"{_f(r['sorties_to_spec_sd'], '<5.2f')}    {_f(r['true_rmse_mean'], '.4f')}  "
            f"{_f(r['coverage_2sigma_mean'], '8.3f')}"
        )
    lines += ["", "one-sided Welch t-tests, H1: mean(a) > mean(b) (b needs less); a = the larger "
              "mean, all ordered pairs in the JSON", "  group     metric            a > b"
              "                    t       df        p   censored a, b"]  # fmt: skip
    pols = summary["policies"]
    for w in summary["welch"]:
        field = "fuel_lb" if w["metric"] == "fuel_to_spec_lb" else "sorties_to_spec"
        ma = pols[f"{w['group']}/{w['a']}"][f"{field}_mean"]
        mb = pols[f"{w['group']}/{w['b']}"][f"{field}_mean"]
        if ma is None or mb is None or ma < mb or (ma == mb and w["a"] > w["b"]):
            continue
        pair = f"{w['a']} > {w['b']}"
        lines.append(
            f"  {w['group']:<9} {w['metric']:<17} {pair:<22} {_f(w['t'], '7.2f')}  "
            f"{_f(w['df'], '6.1f')}  {_f(w['p'], '7.4f')}   {w['censored_a']}/{w['n_a']}, "
            f"{w['censored_b']}/{w['n_b']}"
            + ("" if w["conservative"] else "  b censored: no evidence")
        )
    return lines


def write_burn_down(entries: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """burn_down_by_policy.png: the spec's Cm statistic against cumulative fuel, one line per
    program, one colour per policy, one panel per profile (and truth)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FormatStrFormatter

    groups = list(dict.fromkeys(_group(e) for e in entries))
    if not groups:
        return []
    pols = list(dict.fromkeys(e["policy"] for e in entries))
    colours = {p: f"C{i}" for i, p in enumerate(pols)}
    fig, axes = plt.subplots(1, len(groups), figsize=(7 * len(groups), 4.5), squeeze=False)
    for ax, group in zip(axes[0], groups, strict=True):
        seen = set()
        for e in (e for e in entries if _group(e) == group):
            pts = e["burn_down"]
            if not pts:
                continue
            label = None if e["policy"] in seen else e["policy"]
            seen.add(e["policy"])
            ax.plot([p["cum_fuel_lb"] for p in pts], [p["cm_2sigma"] for p in pts], "-",
                    color=colours[e["policy"]], lw=1.2, alpha=0.8, label=label)  # fmt: skip
            x, y = pts[-1]["cum_fuel_lb"], pts[-1]["cm_2sigma"]
            ax.plot([x], [y], "o" if e["spec_met"] else "x", color=colours[e["policy"]], ms=6)
        level = entries[0]["spec_level"]
        ax.axhline(level, color="k", lw=1, ls="--", label=f"spec level {level:g}")
        ax.set_xlabel("cumulative fuel, lb")
        ax.set_ylabel("spec's Cm 2σ statistic (reachable grid)")
        ax.set_yscale("log")  # the first sortie's drop and the approach to the level both show
        for axis in (ax.yaxis.set_major_formatter, ax.yaxis.set_minor_formatter):
            axis(FormatStrFormatter("%.3g"))
        ax.set_title(f"{group}: burn-down per program\n(o: spec met, x: not met; the spec's "
                     "derivative bands are not drawn)", fontsize=9)  # fmt: skip
        ax.legend(fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "burn_down_by_policy.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def write_reports(out: Path, data: dict[str, Any], lines: Sequence[str]) -> None:
    """OUT/report.json and OUT/report.txt, beside the program folders."""
    atomic_write_text(out / "report.json", json.dumps(data, indent=1) + "\n")
    atomic_write_text(out / "report.txt", "\n".join(lines) + "\n")
