"""Which X-Plane version's map decodes the wire: `--xplane 11|12|auto`, and refusing what does
not fit.

X-Plane 11 and 12 lay out DATA rows differently (row 16 is Q, P, R in rad/s on 11 but P, Q, R
in deg/s on 12; 12 moved the aircraft atmosphere out of row 6), so a packet decoded with the
wrong map gives plausible-looking garbage. ``auto`` asks the simulator over RREF for
``sim/version/xplane_internal_version`` (e.g. 120100 for 12.1.0; the major version is
value // 10000, as ArduPilot's SIM_XPlane does) and picks the map. With any choice every DATA
packet is checked against the map's ``fit`` rules and refused, with one line saying why and
what to do, when it does not fit: a refused packet is never recorded, and the refusal sticks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from ftplan.core.errors import FtplanError
from ftplan.telemetry.channels import Frame
from ftplan.telemetry.xplane import PacketError, XPlaneConfig, xplane_map

VERSION_DATAREF = "sim/version/xplane_internal_version"
VERSION_INDEX = 99_999  # RREF client index of the version query, far from the channel indices
CHOICES = ("11", "12", "auto")
_MIN_V_FPS = 100.0  # below this airspeed q-bar is too small to compare


def major_version(internal: float) -> int:
    """12 from 120100 (sim/version/xplane_internal_version or a BECN beacon's version)."""
    return int(round(internal)) // 10000


def misfit(records: Mapping[int, Sequence[float]], frame: Frame, cfg: XPlaneConfig) -> str | None:
    """Why these DATA records (and their decoded frame) do not fit `cfg`, or None."""
    fit, v = cfg.fit, cfg.version
    other = 12 if v == 11 else 11
    hint = f"this looks like X-Plane {other}: use --xplane {other} (or auto)"
    if fit.max_row is not None:
        foreign = sorted(i for i in records if i > fit.max_row and i not in cfg.data)
        if foreign:
            return (
                f"DATA row {foreign[0]} does not exist in X-Plane {v} (rows 0-{fit.max_row}): "
                f"{hint}"
            )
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
    qbar, rho, vt = frame.get("qbar_psf"), frame.get("rho_slugft3"), frame.get("vtrue_fps")
    if qbar is not None and rho is not None and vt is not None and vt > _MIN_V_FPS:
        expect = 0.5 * rho * vt * vt
        if not abs(qbar - expect) <= fit.qbar_tolerance * max(abs(qbar), expect):
            return (
                f"DATA q-bar {qbar:.0f} psf disagrees with rho V^2/2 = {expect:.0f} psf: the "
                f"atmosphere row is not what the X-Plane {v} map says; {hint}"
            )
    return None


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
        """auto: a row only one map claims as its signature (the stand-in's 250) decides."""
        if self.awaiting_version:
            for m in self.maps.values():
                if any(i in records for i in m.fit.auto_rows):
                    self.cfg = m
                    return

    def refuse(self, message: str) -> None:
        if self.refused is None:
            self.refused = message

    def no_version_reply(self, where: str) -> None:
        self.refuse(
            f"--xplane auto: no reply to {VERSION_DATAREF} from {where} in {self.timeout_s:g} s "
            "(X-Plane 12: Settings > Network must accept incoming connections); say --xplane "
            "11 or 12"
        )

    def check(self, records: Mapping[int, Sequence[float]], frame: Frame) -> None:
        """PacketError("map_mismatch") when refused now or before."""
        if self.refused is None and self.cfg is not None:
            why = misfit(records, frame, self.cfg)
            if why is not None:
                self.refuse(why)
        if self.refused is not None:
            raise PacketError("map_mismatch", self.refused)
