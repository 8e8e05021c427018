"""How many DATA datagrams it takes to decide which X-Plane layout is on the wire.

One datagram never decides: any sender can reach the port, and a single record with index 9999
(or a lone row 4) says nothing about the simulator. ``MisfitEvidence`` refuses the chosen map
only after MISFIT_DATAGRAMS consecutive well-formed datagrams, spanning at least MISFIT_SPAN_S,
fit the other version's map and not this one (datagrams that fit neither are noise and neither
add nor reset; one that fits this map resets). ``LayoutEvidence`` is `--xplane auto`'s
fallback when the simulator does not answer the version query: the layout that the last
LAYOUT_DATAGRAMS consecutive datagrams *prove* (they fit that map and its atmosphere row agrees
with the airspeed, q-bar = rho V^2 / 2, which row 6 on 11 and row 151 on 12 do, and nothing
else does).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ftplan.telemetry.channels import Frame
from ftplan.telemetry.xplane import PacketError, XPlaneConfig, frame_from_records

MISFIT_DATAGRAMS = 5  # consecutive datagrams of the other layout before the map is refused
MISFIT_SPAN_S = 1.0  # ... and over at least this long: a flood between two good frames is not
LAYOUT_DATAGRAMS = 5  # consecutive datagrams proving one layout: auto takes that map
MIN_V_FPS = 100.0  # below this airspeed q-bar is too small to compare

Records = Mapping[int, Sequence[float]]


def decode_fit(records: Records, cfg: XPlaneConfig) -> tuple[Frame, tuple[int, ...]] | None:
    """(frame, unmapped rows) of the records under cfg, or None when no row is in the map."""
    try:
        return frame_from_records(records, cfg)
    except PacketError:
        return None


def foreign_rows(records: Records, cfg: XPlaneConfig) -> list[int]:
    """Rows beyond the version's highest row that the map does not know, sorted."""
    top = cfg.fit.max_row
    return [] if top is None else sorted(i for i in records if i > top and i not in cfg.data)


def atmosphere_agrees(frame: Frame, tolerance: float) -> bool | None:
    """Whether q-bar agrees with rho V^2 / 2 (None: not all three sent, or too slow to tell)."""
    qbar, rho, vt = frame.get("qbar_psf"), frame.get("rho_slugft3"), frame.get("vtrue_fps")
    if qbar is None or rho is None or vt is None or not vt > MIN_V_FPS:
        return None
    expect = 0.5 * rho * vt * vt
    return abs(qbar - expect) <= tolerance * max(abs(qbar), expect)


class MisfitEvidence:
    """Consecutive datagrams that fit another version's map, for MapSelector.check."""

    def __init__(self) -> None:
        self.count = 0
        self.since: float | None = None

    def fits_this(self) -> None:
        self.count, self.since = 0, None

    def fits_other(self, now: float) -> bool:
        """One more; True once the evidence is sustained (the map is then refused)."""
        self.count += 1
        self.since = now if self.since is None else self.since
        return self.count >= MISFIT_DATAGRAMS and now - self.since >= MISFIT_SPAN_S


class LayoutEvidence:
    """The layout the last datagrams proved, for `--xplane auto` without a version reply (and
    the stand-in's signature row, which settles auto without asking)."""

    version: int | None
    count: int

    def __init__(self) -> None:
        self.reset()

    def observe(self, proven: int | None) -> None:
        """proven: the one version whose layout this datagram proves, None when it proves none
        (noise: the run goes on)."""
        if proven is None:
            return
        if proven == self.version:
            self.count += 1
        else:
            self.version, self.count = proven, 1

    def reset(self) -> None:
        self.version, self.count = None, 0

    def settled(self) -> int | None:
        return self.version if self.count >= LAYOUT_DATAGRAMS else None
