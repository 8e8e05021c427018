"""The content type every presentation function returns, and how a number becomes text."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

MISSING = "—"  # the one marker for a value that is not known (no model yet, not measured, ...)


@dataclass(frozen=True)
class Row:
    """One line of a panel: label, value text and its unit (or a short note), and a style hint
    the front end may honour ("" plain, "dim", "warn")."""

    label: str
    value: str
    unit: str = ""
    style: str = ""


def number(x: float | int | None, spec: str) -> str:
    """x formatted, or MISSING when it is None or not finite."""
    if x is None or isinstance(x, bool) or not isinstance(x, (int, float)):
        return MISSING
    if isinstance(x, float) and not math.isfinite(x):
        return MISSING
    return format(x, spec)


def with_unit(x: float | int | None, spec: str, unit: str) -> str:
    """'0.084 g', or MISSING alone (a unit after the marker says nothing)."""
    text = number(x, spec)
    return text if text == MISSING or not unit else f"{text} {unit}"


def one_line(rows: Iterable[Row], labels: Sequence[str]) -> str:
    """'label value unit, ...' of the rows named in `labels` (in that order) that have a
    value: the one-line form of a panel, e.g. the update-and-plan screen's step detail."""
    by_label = {r.label: r for r in rows}
    parts = []
    for label in labels:
        r = by_label.get(label)
        if r is not None and r.value != MISSING:
            parts.append(" ".join(p for p in (r.label, r.value, r.unit) if p))
    return ", ".join(parts)
