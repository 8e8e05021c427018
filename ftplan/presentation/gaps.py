"""The recorder's gap summary of a recorded maneuver, for the debrief's gaps row."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ftplan.core.errors import FtplanError
from ftplan.telemetry.recorder import gap_summary, read_telemetry

if TYPE_CHECKING:
    from ftplan.sortie.folder import Sortie
    from ftplan.telemetry.recorder import GapSummary


def recorded_gaps(sortie: Sortie, index: int) -> GapSummary | None:
    """gap_summary of maneuver `index`'s telemetry; None when it cannot be read."""

    try:
        tel = read_telemetry(sortie.slot_for(index).telemetry_path)
    except FtplanError:
        return None
    return gap_summary(tel.columns["time_s"], sortie.settings.flight.sample_rate_hz)
