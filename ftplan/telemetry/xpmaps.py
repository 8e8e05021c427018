"""Resolve an X-Plane map file for one aircraft before it is validated as an XPlaneConfig.

X-Plane gives some units only in a Data Output column label, and they differ by aircraft
(row 45 fuel flow is lb/h on jets, gal/h on pistons; row 62 tank contents lb or US gal), and
which elevator set is the horizontal tail is aircraft-specific. A map file therefore has an
``aircraft:`` block per aircraft (chosen by the sortie's aircraft name, else ``default``), and
its rows and datarefs refer to it:

- ``unit: aircraft`` on the fuel channels takes ``fuel_flow_unit`` / ``fuel_weight_unit``;
  gallons become pounds through ``fuel_density_lb_per_gal`` (folded into ``scale``);
- ``slot: aircraft`` on ``de_rad`` takes ``elevator_slots`` (the two tail halves);
- ``over: engines`` / ``over: elevator`` expands a dataref with ``{i}`` to one subscription per
  engine (0..engines-1) or per elevator surface.

Works on the raw YAML mapping (this module must not import the codec: the codec imports it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ftplan.core.errors import ConfigError
from ftplan.settings import build, value_range

# X-Plane label -> (unit the codec knows, multiply by the fuel density?)
FUEL_FLOW_UNITS: dict[str, tuple[str, bool]] = {
    "lb/h": ("lb/h", False),
    "gal/h": ("lb/h", True),  # US gallons per hour x lb per gallon
    "kg/h": ("kg/h", False),
    "kg/s": ("kg/s", False),
}
FUEL_WEIGHT_UNITS: dict[str, tuple[str, bool]] = {
    "lb": ("lb", False),
    "gal": ("lb", True),
    "kg": ("kg", False),
}
_UNIT_FROM_AIRCRAFT = {"fuel_flow_pps": "fuel_flow_unit", "fuel_lb": "fuel_weight_unit"}
_SLOTS_FROM_AIRCRAFT = {"de_rad": "elevator_slots"}
_OVER = {"engines": "engines", "elevator": "elevator_surfaces"}


@dataclass(frozen=True)
class AircraftMap:
    """The aircraft-dependent part of an X-Plane map."""

    engines: int = field(metadata=value_range(1, 16))
    fuel_flow_unit: str
    fuel_weight_unit: str
    fuel_density_lb_per_gal: float = field(metadata=value_range(0.0, 20.0, open_lo=True))
    elevator_slots: tuple[int, ...]
    elevator_surfaces: tuple[int, ...]


def _aircraft_block(
    data: dict[str, Any], aircraft: str | None, path: Path
) -> tuple[str, AircraftMap]:
    blocks = data.get("aircraft")
    if blocks is None:
        return "", None  # a map without aircraft-dependent rows
    if not isinstance(blocks, dict) or "default" not in blocks:
        raise ConfigError(f"{path}: aircraft: expected a mapping with a `default` block")
    name = aircraft if aircraft in blocks else "default"
    ac = build(AircraftMap, blocks[name], path, f"aircraft.{name}")
    for key, units in (
        ("fuel_flow_unit", FUEL_FLOW_UNITS),
        ("fuel_weight_unit", FUEL_WEIGHT_UNITS),
    ):
        if getattr(ac, key) not in units:
            raise ConfigError(
                f"{path}: aircraft.{name}.{key}: {getattr(ac, key)!r} is not one of "
                f"{', '.join(units)}"
            )
    if not ac.elevator_slots or not ac.elevator_surfaces:
        raise ConfigError(f"{path}: aircraft.{name}: elevator_slots and elevator_surfaces needed")
    return str(name), ac


def resolve_map(data: dict[str, Any], aircraft: str | None, path: Path) -> dict[str, Any]:
    """The map with its aircraft references replaced for `aircraft`; one-line ConfigError."""
    name, ac = _aircraft_block(data, aircraft, path)
    out = {k: v for k, v in data.items() if k != "aircraft"}
    if name:
        out["aircraft"] = name
    rows = data.get("data")
    if isinstance(rows, dict):
        out["data"] = {
            index: [
                _resolve_slot_map(e, ac, path, f"data.{index}[{i}]") for i, e in enumerate(maps)
            ]
            if isinstance(maps, list)
            else maps
            for index, maps in rows.items()
        }
    refs = data.get("rref")
    if isinstance(refs, list):
        out["rref"] = [
            d for i, e in enumerate(refs) for d in _expand_dataref(e, ac, path, f"rref[{i}]")
        ]
    return out


def _need(ac: AircraftMap | None, path: Path, where: str) -> AircraftMap:
    if ac is None:
        raise ConfigError(f"{path}: {where}: refers to the aircraft block, but there is none")
    return ac


def _resolve_slot_map(e: Any, ac: AircraftMap | None, path: Path, where: str) -> Any:
    if not isinstance(e, dict):
        return e  # build() reports the type error with its own message
    e = dict(e)
    channel = e.get("channel")
    if e.get("unit") == "aircraft":
        key = _UNIT_FROM_AIRCRAFT.get(channel)
        if key is None:
            raise ConfigError(f"{path}: {where}: `unit: aircraft` is only for fuel channels")
        table = FUEL_FLOW_UNITS if channel == "fuel_flow_pps" else FUEL_WEIGHT_UNITS
        unit, by_density = table[getattr(_need(ac, path, where), key)]
        e["unit"] = unit
        if by_density:
            e["scale"] = float(e.get("scale", 1.0)) * _need(ac, path, where).fuel_density_lb_per_gal
    if e.get("slot") == "aircraft":
        key = _SLOTS_FROM_AIRCRAFT.get(channel)
        if key is None:
            raise ConfigError(f"{path}: {where}: `slot: aircraft` is only for de_rad")
        e["slot"] = list(getattr(_need(ac, path, where), key))
    return e


def _expand_dataref(e: Any, ac: AircraftMap | None, path: Path, where: str) -> list[Any]:
    if not isinstance(e, dict) or "over" not in e:
        return [e]
    e = dict(e)
    over = e.pop("over")
    if over not in _OVER:
        raise ConfigError(f"{path}: {where}: over: {over!r} is not one of {', '.join(_OVER)}")
    name = str(e.get("dataref", ""))
    if "{i}" not in name:
        raise ConfigError(f"{path}: {where}: a dataref with `over` needs an {{i}} placeholder")
    got = getattr(_need(ac, path, where), _OVER[over])
    indices = range(got) if isinstance(got, int) else got
    return [{**e, "dataref": name.replace("{i}", str(i))} for i in indices]
