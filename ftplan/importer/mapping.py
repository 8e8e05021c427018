"""The import map (configs/import/*.yaml): which CSV column feeds which ftplan channel.

Loaded with the same typed builder as the settings, so a bad map is one line naming the map
file and the field. Units are the names of the X-Plane codec's unit table (one place for unit
factors); temperature, being an offset scale, is handled by `temperature_unit` alone.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ftplan.core.errors import ConfigError
from ftplan.settings import CONFIG_DIR, build, read_yaml, value_range
from ftplan.telemetry.channels import BY_NAME, Channel
from ftplan.telemetry.xplane import UNITS

# Channels an import may carry beyond the recorder's schema: the tank quantities the
# fuel-dependent inertia uses (ftplan/inertia.py).
TANK_CHANNEL_SPECS = (
    Channel("fuel_left_lb", "lb", "left tank fuel (imported data only)", False),
    Channel("fuel_right_lb", "lb", "right tank fuel (imported data only)", False),
)
TANK_CHANNELS = tuple(c.name for c in TANK_CHANNEL_SPECS)
DERIVED = ("rho_slugft3", "qbar_psf")  # from `density:` and `qbar:`, never a column
TEMPERATURE_UNITS = {"degC": 273.15, "K": 0.0}  # offset to kelvin


@dataclass(frozen=True)
class ColumnMap:
    column: str | tuple[str, ...]  # several columns are summed (per tank, per engine)
    unit: str
    remove_bias: bool = False

    @property
    def columns(self) -> tuple[str, ...]:
        return (self.column,) if isinstance(self.column, str) else self.column


@dataclass(frozen=True)
class TimeMap:
    column: str
    unit: str = "s"


@dataclass(frozen=True)
class EventMap:
    column: str
    min_rows: int = field(default=100, metadata=value_range(2, None))
    min_nz_span_g: float = field(default=1.0, metadata=value_range(0.0, None))


@dataclass(frozen=True)
class DensityMap:
    method: str  # density_altitude | isa
    temperature_column: str = ""
    temperature_unit: str = "degC"
    ft_per_kelvin: float = 120.0


@dataclass(frozen=True)
class QbarMap:
    method: str = "half_rho_v2"


@dataclass(frozen=True)
class ImportMap:
    name: str
    time: TimeMap
    event: EventMap
    channels: dict[str, ColumnMap]
    density: DensityMap
    qbar: QbarMap
    bias_rows: int = field(default=10, metadata=value_range(1, None))
    settings: dict[str, Any] = field(default_factory=dict)
    source: str = ""  # the map file

    def columns_needed(self) -> dict[str, str]:
        """CSV column -> the map field that needs it (for 'missing column' messages)."""
        need = {self.time.column: "time.column", self.event.column: "event.column"}
        for ch, m in self.channels.items():
            for c in m.columns:
                need.setdefault(c, f"channels.{ch}")
        if self.density.method == "density_altitude":
            need.setdefault(self.density.temperature_column, "density.temperature_column")
        return need


def _check(m: ImportMap, file: str) -> None:
    for ch, cm in m.channels.items():
        if ch not in BY_NAME and ch not in TANK_CHANNELS:
            raise ConfigError(f"{file}: channels.{ch}: not a ftplan channel")
        if ch in DERIVED:
            raise ConfigError(f"{file}: channels.{ch}: derived from `density:`/`qbar:`, not mapped")
        if cm.unit not in UNITS:
            raise ConfigError(
                f"{file}: channels.{ch}: unknown unit {cm.unit!r} for column "
                f"{','.join(cm.columns)} (known: {', '.join(UNITS)})"
            )
    need = {"mach", "alpha_rad", "de_rad", "nz_g", "vtrue_fps", "alt_ft", "q_rads", "fuel_lb"}
    missing = sorted(need - set(m.channels))
    if missing:
        raise ConfigError(f"{file}: channels: missing {', '.join(missing)}")
    if m.time.unit not in UNITS:
        raise ConfigError(f"{file}: time.unit: unknown unit {m.time.unit!r}")
    if m.density.method not in ("density_altitude", "isa"):
        raise ConfigError(f"{file}: density.method: 'density_altitude' or 'isa'")
    if m.density.method == "density_altitude":
        if not m.density.temperature_column:
            raise ConfigError(f"{file}: density.temperature_column: missing")
        if m.density.temperature_unit not in TEMPERATURE_UNITS:
            raise ConfigError(
                f"{file}: density.temperature_unit: unknown unit {m.density.temperature_unit!r} "
                f"for column {m.density.temperature_column} (known: degC, K)"
            )
    if m.qbar.method != "half_rho_v2":
        raise ConfigError(f"{file}: qbar.method: only 'half_rho_v2' is implemented")


def load_import_map(path: str | Path) -> ImportMap:
    """Read and validate an import map; a bare name is looked up in configs/import/."""
    path = Path(path)
    if not path.exists() and (CONFIG_DIR / "import" / path).exists():
        path = CONFIG_DIR / "import" / path
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at top level")
    data = dict(data)
    data.pop("source", None)
    settings = data.pop("settings", None) or {}  # validated by load_settings when used
    if not isinstance(settings, dict):
        raise ConfigError(f"{path}: settings: expected a mapping of settings overrides")
    m: ImportMap = build(ImportMap, data, path)
    _check(m, str(path))
    return dataclasses.replace(m, settings=settings, source=str(path))
