"""Predicted vs flown, per planned card and per policy (issue 8): the planner's fuel estimate
against the fuel flown over the same span (transition + maneuver), the synthesized trajectory
against the flown one (RMS of alpha, de, Mach, Nz over the card) and the predicted against the
realised uncertainty reduction. Read from the debriefs; report/prediction.py renders them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ftplan.evaluation.metrics import SortieMetrics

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
                "card": d.maneuver.label(),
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
