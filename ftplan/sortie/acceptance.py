"""Is a recording fit to reach the model? Row cleaning and completeness checks at ingest.

Rows: a row with an empty cell in a required channel is dropped and counted as
``missing_<channel>`` (one blank qbar cell must not reject a whole maneuver); a row the
plausibility gate refuses is dropped and counted as ``implausible_<channel>``. ``clean`` is
deterministic, so update, fit-baseline and plan see the same rows of a file.

Recording: a maneuver is complete when its time stamps strictly increase, it has enough
samples, it is as long as the card, has no gap of a large part of the card, and the flown Nz
reached the card's g_peak and g_min within a tolerance. A cut-short or out-of-order file is
refused at update with one line naming the file and the way on: ``fly --force`` (the file is
kept under discarded/), or ``update --accept-partial`` (soft problems only; recorded in the
debrief as ``accepted_partial``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ftplan.core.errors import SortieError
from ftplan.telemetry.channels import REQUIRED_CHANNELS
from ftplan.telemetry.plausibility import PlausibilityGate
from ftplan.telemetry.recorder import Telemetry

if TYPE_CHECKING:
    from ftplan.maneuvers.card import Maneuver
    from ftplan.settings import Aircraft, Flight

MIN_SAMPLES = 10  # whatever the card: fewer rows cannot show a porpoise at 5 Hz
MIN_SAMPLE_FRACTION = 0.5  # of card duration x sample rate
PEAK_TOLERANCE_G = 0.3  # reached g_peak if Nz >= g_peak - max(this, fraction x (g_peak - 1))
PEAK_TOLERANCE_FRACTION = 0.25
SHORT_TOLERANCE_S = 1.0  # shorter than the card by more than max(this, 5 %) is cut short
MAX_GAP_FRACTION = 0.25  # one gap longer than max(2 s, this x the card) loses a leg
MAX_GAP_HARD_S = 3600.0  # a jump beyond an hour is a broken clock, not a pause


@dataclass(frozen=True)
class Cleaned:
    telemetry: Telemetry  # the rows that may reach the model
    dropped: dict[str, int] = field(default_factory=dict)  # missing_<ch> / implausible_<ch>

    @property
    def implausible(self) -> dict[str, int]:
        return {k: v for k, v in self.dropped.items() if k.startswith("implausible_")}


def clean(tel: Telemetry, aircraft: Aircraft) -> Cleaned:
    """Drop rows with a missing required value or an implausible one (counted by reason)."""
    n = len(tel)
    names = [c for c in REQUIRED_CHANNELS if c in tel]
    gate = PlausibilityGate.for_aircraft(aircraft)
    keep = np.ones(n, dtype=bool)
    dropped: dict[str, int] = {}
    cols = tel.columns
    for i in range(n):
        row = {k: float(v[i]) for k, v in cols.items()}
        why = next((f"missing_{c}" for c in names if not math.isfinite(row[c])), None)
        if why is None:
            why = gate.reason(row, row.get("time_s"))
        if why is not None:
            keep[i] = False
            dropped[why] = dropped.get(why, 0) + 1
    if keep.all():
        return Cleaned(tel)
    kept = {k: v[keep] for k, v in cols.items()}
    return Cleaned(
        Telemetry(kept, tel.maneuver_id, tel.units, tel.path, tel.dropped_partial_line),
        dict(sorted(dropped.items())),
    )


@dataclass(frozen=True)
class Problems:
    """Why a recording is not a complete maneuver. hard: no --accept-partial way out."""

    hard: tuple[str, ...] = ()
    soft: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.hard or self.soft)

    @property
    def all(self) -> tuple[str, ...]:
        return self.hard + self.soft


def _tolerance(g: float) -> float:
    return max(PEAK_TOLERANCE_G, PEAK_TOLERANCE_FRACTION * abs(g - 1.0))


def problems(cleaned: Cleaned, m: Maneuver, flight: Flight, card_duration_s: float) -> Problems:
    """Completeness of one cleaned recording against its card, most telling first."""
    hard: list[str] = []
    soft: list[str] = []
    tel = cleaned.telemetry
    t = np.asarray(tel["time_s"], dtype=float)
    if t.size >= 2:
        back = np.nonzero(np.diff(t) <= 0)[0]
        if back.size:
            hard.append(
                f"time not strictly increasing ({back.size} step(s), first at "
                f"t {t[back[0]]:.6g} -> {t[back[0] + 1]:.6g} s)"
            )
    if t.size < 3:
        hard.append(f"{t.size} usable row(s)")
    elif float(np.max(np.diff(t))) > MAX_GAP_HARD_S:
        hard.append(f"time stamps jump by {float(np.max(np.diff(t))):.3g} s")
    if cleaned.implausible:
        why = ", ".join(
            f"{k.removeprefix('implausible_')} {v}" for k, v in cleaned.implausible.items()
        )
        soft.append(f"{sum(cleaned.implausible.values())} implausible row(s) dropped ({why})")
    if hard:
        return Problems(tuple(hard), tuple(soft))
    nz = np.asarray(tel["nz_g"], dtype=float)
    peak, low = float(np.max(nz)), float(np.min(nz))
    if peak < m.g_peak - _tolerance(m.g_peak):
        soft.append(f"Nz never reached the card's g_peak {m.g_peak:+g} g (peak {peak:+.2f} g)")
    if low > m.g_min + _tolerance(m.g_min):
        soft.append(f"Nz never reached the card's g_min {m.g_min:+g} g (min {low:+.2f} g)")
    duration = float(t[-1] - t[0])
    if duration < card_duration_s - max(SHORT_TOLERANCE_S, 0.05 * card_duration_s):
        soft.append(f"{duration:.1f} s recorded, shorter than the {card_duration_s:.1f} s card")
    gap = float(np.max(np.diff(t)))
    if gap > max(2.0, MAX_GAP_FRACTION * card_duration_s):
        soft.append(f"a {gap:.3g} s gap in the time stamps")
    rate = flight.sample_rate_hz
    need = max(MIN_SAMPLES, math.ceil(MIN_SAMPLE_FRACTION * card_duration_s * rate))
    if t.size < need:
        soft.append(
            f"{t.size} usable samples, fewer than the {need} a {card_duration_s:.1f} s card needs"
        )
    return Problems(tuple(hard), tuple(soft))


def refusal(path: str | Path, found: Problems, sortie_dir: str | Path) -> SortieError:
    """The one-line error for an incomplete recording, with the way on."""
    lst = found.all
    more = f" (and {len(lst) - 1} more: {'; '.join(lst[1:])})" if len(lst) > 1 else ""
    way = f"fly it again with `ftplan fly {sortie_dir} --force` (this file is kept in discarded/)"
    if not found.hard:
        way += f", or keep it with `ftplan update {sortie_dir} --accept-partial`"
    return SortieError(f"{path}: incomplete recording: {lst[0]}{more}; {way}")


def debrief_fields(cleaned: Cleaned, found: Problems) -> dict[str, Any]:
    """What the debrief records about the rows dropped and the problems accepted."""
    return {"dropped_rows": dict(cleaned.dropped), "accepted_partial": tuple(found.soft)}
