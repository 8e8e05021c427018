"""X-Plane channel maps: one version's DATA index map and RREF dataref list for one
aircraft (configs/xplane11.yaml, configs/xplane12.yaml; the per-aircraft blocks are resolved by
telemetry/xpmaps.py), validated against the wire format and the channel list.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ftplan.core.errors import ConfigError
from ftplan.settings import CONFIG_DIR, build, read_yaml
from ftplan.telemetry.channels import BY_NAME
from ftplan.telemetry.xpformat import HEADER_BYTES, RECORD, SLOTS_PER_RECORD, UNITS
from ftplan.telemetry.xpmaps import resolve_map

# The stand-in speaks X-Plane 11's DATA layout (plus its private row 250), so 11 is the default.
DEFAULT_XPLANE_CONFIG = CONFIG_DIR / "xplane11.yaml"

COMBINE = ("sum", "mean")  # several slots/datarefs: engines and tanks add up, tail halves average


@dataclass(frozen=True)
class SlotMap:
    """One channel read from a DATA record: slot(s), X-Plane unit, extra scale."""

    channel: str
    unit: str
    slot: int | tuple[int, ...]  # several slots are combined (per engine, per tank, tail halves)
    scale: float = 1.0
    combine: str = "sum"

    @property
    def slots(self) -> tuple[int, ...]:
        return (self.slot,) if isinstance(self.slot, int) else self.slot

    @property
    def factor(self) -> float:
        return UNITS[self.unit] * self.scale


@dataclass(frozen=True)
class DatarefMap:
    """One RREF subscription: dataref name, channel, X-Plane unit, extra scale."""

    dataref: str
    channel: str
    unit: str
    scale: float = 1.0
    combine: str = "sum"

    @property
    def factor(self) -> float:
        return UNITS[self.unit] * self.scale


@dataclass(frozen=True)
class FitRules:
    """When DATA on the wire does not fit this map (telemetry/xpversion.py applies them)."""

    max_row: int | None = None  # a higher row not in the map belongs to another version
    max_rate_rad_s: float = 10.0  # |p|, |q|, |r| above this: row 16 has another unit/order
    qbar_tolerance: float = 0.3  # relative |qbar - rho V^2 / 2| allowed when both are sent
    required_rows: tuple[int, ...] = ()  # rows every packet of this version carries
    # a DATA row that settles `--xplane auto` on this map without asking (ftplan's stand-in)
    auto_rows: tuple[int, ...] = ()


@dataclass(frozen=True)
class XPlaneConfig:
    """One X-Plane version's DATA index map and RREF dataref list, resolved for one aircraft."""

    data: dict[int, tuple[SlotMap, ...]]
    rref: tuple[DatarefMap, ...] = ()
    version: int = 11
    rref_freq_hz: int = 5
    command_port: int = 49000  # X-Plane's UDP receive port (RREF requests, version query)
    fit: FitRules = FitRules()
    aircraft: str = ""  # which aircraft block of the map file was applied
    # printed when `fly` starts: what nobody has verified, for DATA ("data") and RREF ("rref")
    unconfirmed: dict[str, tuple[str, ...]] = field(default_factory=dict)
    max_datagram_bytes: int = 9221
    source: str = ""

    def __post_init__(self) -> None:
        _validate(self, self.source or "xplane config")
        # Decoding table, built once: index -> ((channel, slots, factor, mean), ...).
        table = {
            i: tuple((m.channel, m.slots, m.factor, m.combine == "mean") for m in maps)
            for i, maps in self.data.items()
        }
        object.__setattr__(self, "_decode_table", table)

    def channels(self) -> tuple[str, ...]:
        """Channels the DATA map provides, in map order."""
        return tuple(s.channel for maps in self.data.values() for s in maps)


def _validate(cfg: XPlaneConfig, file: str) -> None:
    def fail(where: str, problem: str) -> None:
        raise ConfigError(f"{file}: {where}: {problem}")

    seen: dict[str, int] = {}
    for index, maps in cfg.data.items():
        if not 0 <= index < 2**31:
            fail(f"data.{index}", "record index must be a non-negative 32-bit integer")
        used: set[int] = set()
        for i, m in enumerate(maps):
            where = f"data.{index}[{i}]"
            if m.channel not in BY_NAME or m.channel == "time_s":
                fail(where, f"unknown channel {m.channel!r}")
            if m.unit not in UNITS:
                fail(where, f"unknown unit {m.unit!r} (known: {', '.join(UNITS)})")
            if m.combine not in COMBINE:
                fail(where, f"combine must be one of {', '.join(COMBINE)}")
            if m.channel in seen:
                fail(where, f"channel {m.channel} already read from record {seen[m.channel]}")
            seen[m.channel] = index
            for s in m.slots:
                if not 0 <= s < SLOTS_PER_RECORD or s in used:
                    fail(where, f"slot {s} is outside 0..7 or used twice")
                used.add(s)
    for i, d in enumerate(cfg.rref):
        where = f"rref[{i}]"
        if d.channel not in BY_NAME or d.channel == "time_s":
            fail(where, f"unknown channel {d.channel!r}")
        if d.unit not in UNITS:
            fail(where, f"unknown unit {d.unit!r}")
        if not d.dataref.isascii() or not 0 < len(d.dataref) < 400:
            fail(where, "dataref must be 1..399 ASCII characters")
        if d.combine not in COMBINE:
            fail(where, f"combine must be one of {', '.join(COMBINE)}")
    if cfg.version not in (11, 12):
        fail("version", "must be 11 or 12")
    if not 0 < cfg.command_port < 65536:
        fail("command_port", "must be a UDP port 1..65535")
    if not 1 <= cfg.rref_freq_hz <= 1000:
        fail("rref_freq_hz", "must be 1..1000")
    if cfg.max_datagram_bytes < HEADER_BYTES + RECORD.size:
        fail("max_datagram_bytes", f"must be at least {HEADER_BYTES + RECORD.size}")


def load_xplane_config(path: str | Path | None = None, aircraft: str | None = None) -> XPlaneConfig:
    """Read, resolve for `aircraft` (the map's block of that name, else `default`) and validate
    a map file (default configs/xplane11.yaml); one-line ConfigError on problems."""
    path = Path(path) if path is not None else DEFAULT_XPLANE_CONFIG
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at top level")
    data = {**resolve_map(data, aircraft, path), "source": str(path)}
    return build(XPlaneConfig, data, path)


_maps: dict[tuple[int, str | None], XPlaneConfig] = {}


def xplane_map(version: int, aircraft: str | None = None) -> XPlaneConfig:
    """The shipped map for X-Plane `version` (11 or 12), resolved for `aircraft`, loaded once."""
    key = (version, aircraft)
    if key not in _maps:
        if version not in (11, 12):
            raise ConfigError(f"X-Plane {version}: ftplan has channel maps for 11 and 12 only")
        _maps[key] = load_xplane_config(CONFIG_DIR / f"xplane{version}.yaml", aircraft)
    return _maps[key]


def default_config() -> XPlaneConfig:
    """The X-Plane 11 map (the stand-in's layout), default aircraft, loaded once."""
    return xplane_map(11)
