"""The predicted-vs-flown tables (evaluation/prediction.py computes them)."""

from __future__ import annotations

from typing import Any

from rich.markup import escape
from rich.table import Table

from ftplan.evaluation.metrics import SortieMetrics
from ftplan.evaluation.prediction import card_rows
from ftplan.presentation import number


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
