"""Which X-Plane version's map decodes the wire: `--xplane 11|12|auto`, and refusing what does
not fit.

X-Plane 11 and 12 lay out DATA rows differently (row 16 is Q, P, R in rad/s on 11 but P, Q, R
in deg/s on 12; 12 moved the aircraft atmosphere out of row 6), so a packet decoded with the
wrong map gives plausible-looking garbage. ``auto`` asks the simulator over RREF for
``sim/version/xplane_internal_version`` (e.g. 120100 for 12.1.0; the major version is
value // 10000, as ArduPilot's SIM_XPlane does) and picks the map; without a reply it takes
the layout the arriving DATA rows prove, else refuses (telemetry/xpevidence.py). With any
choice every DATA packet is checked against the map's ``fit`` rules: a packet that does not fit
is dropped and counted, and once the misfits are sustained evidence of the other version the
map is refused, with one line saying why and what to do; a refused packet is never recorded,
and the refusal sticks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from ftplan.core.errors import FtplanError
from ftplan.telemetry.channels import Frame
from ftplan.telemetry.xpevidence import (
    LayoutEvidence,
    MisfitEvidence,
    atmosphere_agrees,
    decode_fit,
    foreign_rows,
)
from ftplan.telemetry.xplane import PacketError, XPlaneConfig, xplane_map

VERSION_DATAREF = "sim/version/xplane_internal_version"
VERSION_INDEX = 99_999  # RREF client index of the version query, far from the channel indices
CHOICES = ("11", "12", "auto")


def major_version(internal: float) -> int:
    """12 from 120100 (sim/version/xplane_internal_version or a BECN beacon's version)."""
    return int(round(internal)) // 10000


def misfit(records: Mapping[int, Sequence[float]], frame: Frame, cfg: XPlaneConfig) -> str | None:
    """Why these DATA records (and their decoded frame) do not fit `cfg`, or None."""
    fit, v = cfg.fit, cfg.version
    other = 12 if v == 11 else 11
    hint = f"this looks like X-Plane {other}: use --xplane {other} (or auto)"
    foreign = foreign_rows(records, cfg)
    if foreign:
        return f"DATA row {foreign[0]} does not exist in X-Plane {v} (rows 0-{fit.max_row}): {hint}"
    missing = [i for i in fit.required_rows if i not in records]
    if missing:
        return (
            f"DATA has no row {missing[0]}, which the X-Plane {v} map needs: tick it on X-Plane "
            f"{v}'s Data Output screen, or if X-Plane {other} is sending, use --xplane {other}"
        )
    for ch in ("p_rads", "q_rads", "r_rads"):
        rate = frame.get(ch)
        if rate is not None and abs(rate) > fit.max_rate_rad_s:
            return (
                f"DATA row 16 gives {ch[0]} = {rate:.1f} rad/s (> {fit.max_rate_rad_s:g}) with the "
                f"X-Plane {v} map: {hint}"
            )
    if atmosphere_agrees(frame, fit.qbar_tolerance) is False:
        expect = 0.5 * frame["rho_slugft3"] * frame["vtrue_fps"] ** 2
        return (
            f"DATA q-bar {frame['qbar_psf']:.0f} psf disagrees with rho V^2/2 = {expect:.0f} psf: "
            f"the atmosphere row is not what the X-Plane {v} map says; {hint}"
        )
    return None


def fits(records: Mapping[int, Sequence[float]], cfg: XPlaneConfig) -> bool:
    """Whether the records decode under cfg (a row of it) and break none of its fit rules."""
    got = decode_fit(records, cfg)
    return got is not None and misfit(records, got[0], cfg) is None


def proves(records: Mapping[int, Sequence[float]], cfg: XPlaneConfig) -> bool:
    """fits, and the map's atmosphere row agrees with the airspeed (only that layout's does)."""
    got = decode_fit(records, cfg)
    return (
        got is not None
        and misfit(records, got[0], cfg) is None
        and atmosphere_agrees(got[0], cfg.fit.qbar_tolerance) is True
    )


class VersionRefused(FtplanError):
    """The telemetry on the wire does not fit the chosen X-Plane map (one line, what to do)."""


class MapSelector:
    """The map for `--xplane 11|12|auto` and the refusal state, shared by the listener thread
    and whoever reads it (assignments of whole objects only, so no lock is needed)."""

    def __init__(
        self,
        choice: str = "auto",
        aircraft: str | None = None,
        maps: Mapping[int, XPlaneConfig] | None = None,
        timeout_s: float = 5.0,
    ) -> None:
        if choice not in CHOICES:
            raise FtplanError(f"--xplane: {choice!r} is not one of {', '.join(CHOICES)}")
        self.choice = choice
        self.maps = (
            dict(maps) if maps is not None else {v: xplane_map(v, aircraft) for v in (11, 12)}
        )
        self.timeout_s = timeout_s
        self.cfg: XPlaneConfig | None = None if choice == "auto" else self.maps[int(choice)]
        self.internal_version: int | None = None
        self.refused: str | None = None
        self.note: str | None = None  # how auto chose the map when the simulator did not say
        self._misfits = MisfitEvidence()
        self._layout = LayoutEvidence()
        self._signature = LayoutEvidence()  # consecutive datagrams with an auto_rows row

    @property
    def awaiting_version(self) -> bool:
        return self.cfg is None and self.refused is None

    @property
    def max_datagram_bytes(self) -> int:
        return max(m.max_datagram_bytes for m in self.maps.values())

    @property
    def command_port(self) -> int:
        return (self.cfg or self.maps[11]).command_port

    def on_version(self, internal: float) -> None:
        """The simulator said its version (RREF reply or BECN beacon)."""
        if not math.isfinite(internal) or self.internal_version is not None:
            return
        self.internal_version = int(round(internal))
        major = major_version(internal)
        if self.choice == "auto":
            if major in self.maps:
                self.cfg = self.maps[major]
            else:
                self.refuse(
                    f"X-Plane reports version {self.internal_version}: ftplan has channel maps "
                    "for 11 and 12 only; say --xplane 11 or 12 to use one of them"
                )
        elif major != int(self.choice) and major in self.maps:
            self.refuse(
                f"X-Plane reports version {self.internal_version} but --xplane {self.choice} was "
                f"given: use --xplane {major} (or auto)"
            )

    def settle_from_rows(self, records: Mapping[int, Sequence[float]]) -> None:
        """auto: a row only one map claims as its signature (the stand-in's 250) decides, once
        LAYOUT_DATAGRAMS datagrams in a row carry it (one stray datagram never does)."""
        if not self.awaiting_version:
            return
        hit = next(
            (v for v, m in self.maps.items() if any(i in records for i in m.fit.auto_rows)), None
        )
        if hit is None:
            self._signature.reset()
            return
        self._signature.observe(hit)
        if self._signature.settled() is not None:
            self.cfg = self.maps[hit]

    def refuse(self, message: str) -> None:
        if self.refused is None:
            self.refused = message

    def observe(self, records: Mapping[int, Sequence[float]]) -> None:
        """auto, awaiting the version: note which layout these rows prove (the fallback)."""
        proven = [v for v, m in self.maps.items() if proves(records, m)]
        self._layout.observe(proven[0] if len(proven) == 1 else None)

    def no_version_reply(self, where: str) -> None:
        """The version query timed out: take the layout the DATA rows proved, else refuse."""
        asked = f"no reply to {VERSION_DATAREF} from {where} in {self.timeout_s:g} s"
        v = self._layout.settled()
        if self.awaiting_version and v is not None:
            self.cfg = self.maps[v]
            row = next(
                (i for i, ms in self.cfg.data.items() for m in ms if m.channel == "qbar_psf"), "?"
            )
            self.note = (
                f"--xplane auto: {asked}; the DATA rows fit X-Plane {v}'s layout only (row {row}"
                f" q-bar = rho V^2/2), so its map decodes them (--xplane {v} skips the question)"
            )
            return
        self.refuse(
            f"--xplane auto: {asked} (X-Plane 12: Settings > Network must accept incoming "
            "connections), and the DATA rows do not show the layout (tick rows 3 and 6 on 11, "
            "3 and 151 on 12, airborne); say --xplane 11 or 12"
        )

    def check(
        self, records: Mapping[int, Sequence[float]], now: float
    ) -> tuple[Frame, tuple[int, ...]]:
        """(frame, unmapped rows) of DATA records under the chosen map, or PacketError: one
        datagram that does not fit is dropped as ``unknown_row`` (a row this version does not
        have), ``unknown_index`` (no row of the map) or ``map_misfit``; ``map_mismatch`` once
        the map is refused (sustained evidence of the other version, now or before)."""
        cfg = self.cfg
        if self.refused is None and cfg is not None:
            got = decode_fit(records, cfg)
            why = misfit(records, got[0] if got is not None else {}, cfg)
            if got is not None and why is None:
                self._misfits.fits_this()
                return got
            other = [m for v, m in self.maps.items() if v != cfg.version and fits(records, m)]
            if other and self._misfits.fits_other(now):
                o = other[0].version
                self.refuse(
                    why or f"DATA rows fit X-Plane {o}, not {cfg.version}: use --xplane {o}"
                )
            if self.refused is None:
                if foreign_rows(records, cfg):
                    raise PacketError("unknown_row", why or "")
                raise PacketError("unknown_index" if got is None else "map_misfit", why or "")
        if self.refused is not None:
            raise PacketError("map_mismatch", self.refused)
        raise PacketError("awaiting_version")
