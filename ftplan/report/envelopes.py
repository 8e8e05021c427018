"""The envelope figures of a built report (evaluation/envelope.py maps the belief)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ftplan.evaluation.envelope import envelopes_for, write_envelope_figures
from ftplan.report.summary import group_of


def write_report_envelopes(paths: Iterable[str | Path], report: Any, out: str | Path) -> list[Path]:
    """The envelope figures of a built report (fine maps of the same sorties / policies)."""
    fine = report.fine_envelopes  # built with the report (build_report(figures=True))
    if not fine:
        groups = group_of(report.metrics)  # the report's rows: policy, or profile/policy
        fine = envelopes_for(list(paths), groups, fine=True)
    return write_envelope_figures(fine, out)
