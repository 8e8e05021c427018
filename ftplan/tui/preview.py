"""The debrief's preview: the flying half of the debrief, read from the just-saved telemetry.

Shown before the director accepts (before update): flight quality, gaps, the link's drops as
the cockpit logged them, and what acceptance.py finds incomplete.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ftplan.core.errors import FtplanError
from ftplan.sortie.folder import Card, Sortie
from ftplan.tui.screens.debrief import DebriefView

if TYPE_CHECKING:
    from ftplan.telemetry.recorder import Telemetry


def logged_drops(sortie: Sortie, index: int) -> dict[str, int] | None:
    """Drops the cockpit logged when it stopped this maneuver's recording (None: not logged)."""
    try:
        events = sortie.events()
    except FtplanError:
        return None
    for ev in reversed(events):
        if ev.get("event") == "recording_link" and ev.get("index") == index:
            drops = ev.get("drops")
            return {str(k): int(v) for k, v in drops.items()} if isinstance(drops, dict) else None
        if ev.get("event") == "recording_started" and ev.get("index") == index:
            return None  # recorded without the cockpit (e.g. headless fly)
    return None


def preview_debrief(sortie: Sortie, card: Card, drops: dict[str, int] | None) -> DebriefView:
    """The flying half of the debrief, straight from the just-saved telemetry (before update)."""
    from ftplan.sortie.data import last_fuel_and_mach
    from ftplan.sortie.debrief import flight_quality
    from ftplan.telemetry.recorder import gap_summary, read_telemetry

    slot = sortie.slot_for(card.index)
    m = card.maneuver
    title = card.title()
    try:
        tel = read_telemetry(slot.telemetry_path)
        cols = {k: tel.columns[k] for k in ("time_s", "nz_g", "mach", "fuel_lb")}
        # fuel since the previous card's last row, as update will record it (issue 25)
        prev = last_fuel_and_mach(sortie, before=card.index)
        fuel_before = None if prev is None else prev[0]
        q = flight_quality(card.index, card.kind, m, sortie.settings.flight, cols, "", fuel_before)
    except FtplanError as e:
        return DebriefView(
            title, m, None, drops=drops, notes=(str(e),), after_accept=after_accept(sortie, card)
        )
    t = cols["time_s"]
    lag = q.align_lag_s or 0.0
    flown_t = [float(x - t[0] - lag) for x in t]  # on the card's clock, as the debrief aligned it
    return DebriefView(
        title=title,
        maneuver=m,
        quality=q,
        gaps=gap_summary(t, sortie.settings.flight.sample_rate_hz),
        drops=drops,
        flown_t=flown_t,
        flown_nz=[float(x) for x in cols["nz_g"]],
        path=str(slot.telemetry_path),
        notes=completeness_notes(sortie, card, tel),
        after_accept=after_accept(sortie, card),
    )


def after_accept(sortie: Sortie, card: Card) -> str:
    """What accepting this card's recording runs (the update-and-plan screen's steps): baseline
    cards are fixed, so only the last one is followed by fit-baseline and the first plan."""
    if card.kind != "baseline":
        return "update the model, then plan the next card"
    n = sortie.n_baseline
    if card.index < n:
        return f"ingest it, then baseline card {card.index + 1}/{n} (fixed: nothing is planned)"
    return "ingest it, run fit-baseline, then plan the first planned card"


def completeness_notes(sortie: Sortie, card: Card, tel: Telemetry) -> tuple[str, ...]:
    """What acceptance.py finds incomplete, shown before the director accepts: accepting
    ingests the maneuver marked as partial in its debrief (update --accept-partial)."""
    from ftplan.maneuvers.profile import duration_s
    from ftplan.sortie import acceptance

    flight = sortie.settings.flight
    cleaned = acceptance.clean(tel, sortie.settings.aircraft)
    found = acceptance.problems(cleaned, card.maneuver, flight, duration_s(card.maneuver, flight))
    notes = tuple(f"incomplete: {p}" for p in found.all)
    if found.hard:
        return (*notes, "this recording cannot be ingested: discard it and fly the card again")
    if found.soft:
        return (*notes, "accepting ingests it marked as partial in its debrief")
    return ()
