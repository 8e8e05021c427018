"""Typed YAML: build a frozen dataclass from a loaded YAML value, checking types and ranges.

Every failure is one ConfigError line naming the file, the field and the problem. The settings
(ftplan.settings) and the other config files (xplane11.yaml, sim.yaml, import maps) use it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from pathlib import Path
from typing import Any

from ftplan.core.boundedio import clip
from ftplan.core.boundedio import read_yaml as bounded_read_yaml
from ftplan.core.errors import ConfigError
from ftplan.maneuvers.card import Maneuver


def value_range(lo: float | None = None, hi: float | None = None, *, open_lo: bool = False) -> dict:
    """Field metadata that build() checks: lo <= v <= hi (lo < v with open_lo); None = unbounded."""
    return {"range": (lo, hi, open_lo)}


@functools.cache
def type_hints(tp: type) -> dict[str, Any]:
    """typing.get_type_hints, once per class: with postponed annotations each call compiles
    every field's annotation string (~125,000 compiles in a 60-card sortie's settings loads)."""
    return typing.get_type_hints(tp)


def _build(tp: Any, value: Any, where: str, file: str) -> Any:
    """Convert a YAML value to the annotated type, or raise ConfigError naming file and field."""

    def fail(problem: str) -> typing.NoReturn:
        # top level (where == ""): "file: problem", not "file: : problem"
        raise ConfigError(f"{file}: {where}: {problem}" if where else f"{file}: {problem}")

    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _build(a, value, where, file)
            except ConfigError as e:
                errors.append(str(e).split(": ", 2)[-1])
        fail(" or ".join(errors))
    if tp is Maneuver:
        if not isinstance(value, dict):
            fail(f"expected a mapping of maneuver parameters, got {type(value).__name__}")
        try:
            return Maneuver.from_dict(value)
        except (KeyError, TypeError, ValueError) as e:
            fail(f"bad maneuver: {clip(str(e))[1:-1]}")
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            fail(f"expected a mapping, got {type(value).__name__}")
        hints = type_hints(tp)
        known = {f.name for f in dataclasses.fields(tp)}
        unknown = set(value) - known
        if unknown:
            fail(f"unknown field(s) {', '.join(sorted(map(str, unknown)))}")
        kwargs = {}
        for f in dataclasses.fields(tp):
            sub = f"{where}.{f.name}" if where else f.name
            if f.name not in value:
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                    raise ConfigError(f"{file}: {sub}: missing")
                continue
            v = _build(hints[f.name], value[f.name], sub, file)
            rng = f.metadata.get("range")
            if rng is not None and isinstance(v, (int, float)):
                lo, hi, open_lo = rng
                if (lo is not None and (v < lo or (open_lo and v == lo))) or (
                    hi is not None and v > hi
                ):
                    lo_s = "-inf" if lo is None else lo
                    hi_s = "inf" if hi is None else hi
                    bracket = "(" if open_lo else "["
                    raise ConfigError(f"{file}: {sub}: {v} is outside {bracket}{lo_s}, {hi_s}]")
            kwargs[f.name] = v
        return tp(**kwargs)
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            fail(f"expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_build(args[0], v, f"{where}[{i}]", file) for i, v in enumerate(value))
        if len(value) != len(args):
            fail(f"expected {len(args)} values, got {len(value)}")
        return tuple(
            _build(a, v, f"{where}[{i}]", file)
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is dict:
        kt, vt = typing.get_args(tp)
        if not isinstance(value, dict):
            fail(f"expected a mapping, got {type(value).__name__}")
        return {
            _build(kt, k, where, file): _build(vt, v, f"{where}.{k}", file)
            for k, v in value.items()
        }
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            fail(f"expected a number, got {clip(value)}")
        if not math.isfinite(value):
            fail(f"expected a finite number, got {clip(value)}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            fail(f"expected an integer, got {clip(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            fail(f"expected true or false, got {clip(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            fail(f"expected text, got {clip(value)}")
        return value
    raise TypeError(f"config type {tp!r} not supported")  # programming error, not user error


def read_yaml(path: Path) -> Any:
    """Read a YAML file (regular file, size cap, no aliases: ftplan.boundedio) or one-line
    ConfigError."""
    return bounded_read_yaml(path)


def build(tp: type, data: Any, file: str | Path, where: str = "") -> Any:
    """Validate other config files (xplane11.yaml, sim.yaml, ...) as dataclass tp."""
    return _build(tp, data, where, str(file))
