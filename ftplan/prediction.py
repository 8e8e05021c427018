"""Predicted vs flown, per planned card and per policy (issue 8): the planner's fuel estimate
against the fuel flown over the same span (transition + maneuver), the synthesized trajectory
against the flown one (RMS of alpha, de, Mach, Nz over the card) and the predicted against the
realised uncertainty reduction. Read from the debriefs; `report` renders and exports them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from rich.markup import escape
from rich.table import Table

from ftplan.metrics import SortieMetrics
from ftplan.presentation import maneuver_text, number

RMS_KEYS = ("rms_alpha_deg", "rms_de_deg", "rms_mach", "rms_nz_g")


def card_rows(m: SortieMetrics) -> list[dict[str, Any]]:
    """One row per planned card: predicted and flown fuel and their relative error, the
    trajectory RMS, predicted and realised dU and their ratio (None where not recorded)."""
    rows = []
    for j, d in enumerate(m.planned):
        pred = m.predicted_fuel[j] if j < len(m.predicted_fuel) else None
        flown = d.fuel_since_previous_lb
        du_p, du = d.dU_predicted, d.dU
        rows.append(
            {
                "card": maneuver_text(d.maneuver),
                "fuel_predicted_lb": pred,
                "fuel_flown_lb": flown,
                "fuel_rel_error": _ratio(
                    None if pred is None else pred - flown, flown, absolute=True
                ),
                **{k: getattr(d, k) for k in RMS_KEYS},
                "dU_predicted": du_p,
                "dU": du,
                "dU_ratio": _ratio(du, du_p),
            }
        )
    return rows


def _ratio(a: float | None, b: float | None, absolute: bool = False) -> float | None:
    if a is None or b is None or not b or not math.isfinite(a) or not math.isfinite(b):
        return None
    r = a / b
    return abs(r) if absolute else r


def _stats(values: Sequence[float | None]) -> dict[str, float | None]:
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], float)
    if x.size == 0:
        return {"n": 0, "median": None, "p90": None}
    return {"n": int(x.size), "median": float(np.median(x)), "p90": float(np.percentile(x, 90))}


def summarize_prediction(
    metrics: Sequence[SortieMetrics], groups: dict[str, str] | None = None
) -> dict[str, Any]:
    """Per group (and "all"): median and 90th percentile over planned cards. `groups` maps a
    sortie's name to its report row (e.g. "ftplan/mcts"), so that profiles are not pooled;
    without it, sorties group by policy."""
    by: dict[str, list[dict[str, Any]]] = {}
    for m in metrics:
        key = groups.get(m.name, m.policy) if groups else m.policy
        by.setdefault(key, []).extend(card_rows(m))
    by["all"] = [r for rows in list(by.values()) for r in rows]
    keys = ("fuel_rel_error", *RMS_KEYS, "dU_ratio")
    return {p: {k: _stats([r[k] for r in rows]) for k in keys} for p, rows in by.items()}


def _f(x: float | None, spec: str) -> str:
    return number(x, spec)


def card_table(m: SortieMetrics) -> Table:
    """Per planned card, predicted vs flown."""
    t = Table(title=f"{m.name} — predicted vs flown, per planned card")
    cols = ("card", "fuel pred/flown lb", "|err|", "RMS α°", "RMS δe°", "RMS M", "RMS Nz g",
            "ΔU pred/real", "real/pred")  # fmt: skip
    for c in cols:
        t.add_column(c, justify="left" if c == "card" else "right", no_wrap=c == "card")
    for r in card_rows(m):
        t.add_row(
            r["card"],
            f"{_f(r['fuel_predicted_lb'], '.0f')} / {_f(r['fuel_flown_lb'], '.0f')}",
            _f(r["fuel_rel_error"], ".0%"),
            _f(r["rms_alpha_deg"], ".2f"),
            _f(r["rms_de_deg"], ".2f"),
            _f(r["rms_mach"], ".3f"),
            _f(r["rms_nz_g"], ".2f"),
            f"{_f(r['dU_predicted'], '.3f')} / {_f(r['dU'], '.3f')}",
            _f(r["dU_ratio"], ".2f"),
        )
    return t


def policy_table(summary: dict[str, Any], names: dict[str, str]) -> Table:
    """Per policy, medians (90th percentile for fuel) over planned cards."""
    t = Table(
        title="Predicted vs flown per planned card (median over cards)",
        caption="fuel |err| = |predicted - flown| / flown, transition + maneuver; RMS: "
        "synthesized vs flown over the card; ΔU: realised / predicted (J_acq / U_0)",
    )
    cols = ("method", "cards", "fuel |err| med", "p90", "RMS α°", "RMS δe°", "RMS M",
            "RMS Nz g", "ΔU real/pred")  # fmt: skip
    for c in cols:
        t.add_column(c, justify="left" if c == "method" else "right")
    for p, s in summary.items():
        t.add_row(
            escape(names.get(p, p)),  # "MCTS-wIVR [ftplan]" is not rich markup
            str(s["fuel_rel_error"]["n"]),
            _f(s["fuel_rel_error"]["median"], ".0%"),
            _f(s["fuel_rel_error"]["p90"], ".0%"),
            _f(s["rms_alpha_deg"]["median"], ".2f"),
            _f(s["rms_de_deg"]["median"], ".2f"),
            _f(s["rms_mach"]["median"], ".3f"),
            _f(s["rms_nz_g"]["median"], ".2f"),
            _f(s["dU_ratio"]["median"], ".2f"),
        )
    return t
