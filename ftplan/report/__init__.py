"""Reports over sortie folders: per-maneuver tables, Table-III-style policy summaries, one-sided
Welch tests, and the cumulative-dU-versus-maneuver figure (PNG, SVG and terminal rendering).

Works on any sortie folder; X-Plane sorties have no truth, so their true RMSE is None.
`Report` puts together `summary` (statistics, grouping, Welch tests), `terminal` (tables and
the ASCII plot) and `figures` (PNG, SVG); their public names are re-exported here.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.console import Console, Group
from rich.text import Text

from ftplan.evaluation.envelope import envelope_sets, envelope_text
from ftplan.evaluation.metrics import SortieMetrics
from ftplan.evaluation.prediction import summarize_prediction
from ftplan.report import prediction
from ftplan.report.figures import write_figures
from ftplan.report.summary import (
    LOWER_IS_BETTER,
    METRICS,
    POLICY_NAMES,
    POLICY_ORDER,
    cumulative_bands,
    find_sorties,
    fuel_curves,
    group_name,
    group_of,
    load_metrics,
    summarize,
)
from ftplan.report.terminal import (
    cumulative_ascii,
    equal_fuel_table,
    policy_table,
    sortie_table,
    welch_table,
)

__all__ = [
    "LOWER_IS_BETTER",
    "METRICS",
    "POLICY_NAMES",
    "POLICY_ORDER",
    "Report",
    "build_report",
    "cumulative_ascii",
    "cumulative_bands",
    "find_sorties",
    "fuel_curves",
    "group_name",
    "group_of",
    "load_metrics",
    "equal_fuel_table",
    "policy_table",
    "sortie_table",
    "summarize",
    "welch_table",
    "write_figures",
]


NATURAL_WIDTH = 1000  # columns: wider than any report table, so none is shrunk


@dataclass(frozen=True)
class Report:
    metrics: list[SortieMetrics]
    summary: dict[str, Any]
    skipped: tuple[str, ...] = ()
    envelopes: tuple[Any, ...] = ()  # ftplan.envelope.EnvelopeMap per sortie / per policy
    fine_envelopes: tuple[Any, ...] = ()  # the same at figure resolution (figures=True)

    def renderables(self) -> list[Any]:
        maps = [Text(envelope_text(e)) for e in self.envelopes]
        if len(self.metrics) == 1:
            return [sortie_table(self.metrics[0]), prediction.card_table(self.metrics[0]), *maps]
        return [
            policy_table(self.summary),
            equal_fuel_table(self.summary),
            prediction.policy_table(
                self.summary["prediction"], {g: group_name(g) for g in self.summary["prediction"]}
            ),
            welch_table(self.summary),
            Text(cumulative_ascii(self.summary)),
            *maps,
        ]

    def text(self, width: int = NATURAL_WIDTH) -> str:
        """Plain-text rendering (for files and logs): by default a page wider than any table,
        so each is drawn at its natural width, never cut to "…"."""
        console = Console(width=width, record=True, file=_Null(), color_system=None)
        console.print(Group(*self.renderables()))
        return console.export_text()


class _Null:
    def write(self, _s: str) -> int:
        return 0

    def flush(self) -> None:
        pass


def build_report(paths: Iterable[str | Path], figures: bool = False) -> Report:
    """The report of the sorties in `paths`; with figures also the fine envelope maps for
    write_report_envelopes, from the same read of each sortie."""
    paths = list(paths)
    skipped: list[str] = []
    metrics = load_metrics(paths, skipped)
    # envelope maps (issue 11): per sortie for one, per policy for many
    sets = envelope_sets(paths, group_of(metrics), (False, True) if figures else (False,), skipped)
    envs = sets[False]
    summary = summarize(metrics)
    summary["prediction"] = summarize_prediction(metrics, group_of(metrics))
    summary["skipped"] = skipped
    order = list(summary["policies"])  # policy maps in the tables' order
    envs.sort(key=lambda e: order.index(e.name) if e.kind == "policy" else 0)
    summary["envelope"] = [e.summary() for e in envs]
    return Report(metrics, summary, tuple(skipped), tuple(envs), tuple(sets.get(True, ())))
