"""Bounded reading of files a user can edit: regular files only, a size cap, YAML without aliases.

A hand-edited or hostile file must give one line, quickly: a 485-byte YAML anchor bomb expands
to gigabytes, ``/dev/zero`` never ends and a FIFO blocks ``open()`` until a writer appears. So
every sortie/config file is opened non-blocking, checked to be a regular file, read up to a cap,
and YAML is parsed with a loader that refuses anchors and aliases (ftplan never writes them).
Messages quote at most ``QUOTE_CHARS`` characters of any value (``clip``).
"""

from __future__ import annotations

import copy
import os
import stat
from pathlib import Path
from typing import Any

import yaml

from ftplan.core.errors import ConfigError

MAX_YAML_BYTES = 1_000_000  # a config snapshot is ~5 kB, a debrief ~1 kB
MAX_DATA_BYTES = 200_000_000  # telemetry CSV / npz / JSON: hours of 20 Hz data
QUOTE_CHARS = 80


def clip(value: Any, n: int = QUOTE_CHARS) -> str:
    """repr(value), cut to about n characters: an error line never carries a whole file."""
    text = repr(value)
    return text if len(text) <= n else text[: n - 1] + "…"


def check_regular(path: str | Path, limit: int = MAX_DATA_BYTES) -> int:
    """Raise ConfigError unless `path` is a regular file of at most `limit` bytes; its size."""
    try:
        st = os.stat(path)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read: {e.strerror}") from None
    return _check_stat(path, st, limit)


def _check_stat(path: str | Path, st: os.stat_result, limit: int) -> int:
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"{path}: not a regular file (a device, FIFO or folder)")
    if st.st_size > limit:
        raise ConfigError(f"{path}: {st.st_size} bytes, more than the {limit} allowed here")
    return st.st_size


def read_bounded(path: str | Path, limit: int = MAX_DATA_BYTES) -> bytes:
    """The bytes of a regular file of at most `limit` bytes, else one-line ConfigError."""
    try:
        # O_NONBLOCK: a FIFO opens at once instead of waiting for a writer (then fstat refuses it)
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read: {e.strerror}") from None
    with os.fdopen(fd, "rb") as f:
        _check_stat(path, os.fstat(fd), limit)
        try:
            data = f.read(limit + 1)
        except OSError as e:
            raise ConfigError(f"{path}: cannot read: {e.strerror}") from None
    if len(data) > limit:  # grew while we read it
        raise ConfigError(f"{path}: more than the {limit} bytes allowed here")
    return data


class _AliasRefused(yaml.YAMLError):
    pass


class _NoAliasLoader(yaml.SafeLoader):
    """SafeLoader that refuses anchors and aliases (the way a YAML bomb multiplies itself) and
    nesting deeper than _MAX_DEPTH (as the libyaml path does)."""

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            line = event.start_mark.line + 1 if event.start_mark is not None else 0
            raise _AliasRefused(f"line {line}")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            self._depth += 1
            if self._depth > _MAX_DEPTH:
                raise RecursionError
            try:
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1
        return super().compose_node(parent, index)


# libyaml's parser, when PyYAML was built with it: ~5x faster than the pure-Python one on
# ftplan's files (a 128-sortie report parses ~9,000 of them), same SafeConstructor, same values.
# Its composer is C, so aliases are refused, and nesting bounded, by a token scan before it runs.
_CLoader: Any = getattr(yaml, "CSafeLoader", None)
_MAX_DEPTH = 200  # ftplan writes at most ~5 levels; the pure-Python loader stops at ~1,000
_OPEN = (
    yaml.BlockMappingStartToken,
    yaml.BlockSequenceStartToken,
    yaml.FlowMappingStartToken,
    yaml.FlowSequenceStartToken,
)
_CLOSE = (yaml.BlockEndToken, yaml.FlowMappingEndToken, yaml.FlowSequenceEndToken)


def _c_load(text: str) -> Any:
    try:
        _c_scan(text)
    except yaml.YAMLError as e:
        # newer libyaml stops at 1,000 flow levels itself, before a token reaches the scan
        if "nesting depth" in str(getattr(e, "problem", "")):
            raise RecursionError from None
        raise
    return yaml.load(text, Loader=_CLoader)  # noqa: S506 - libyaml's SafeLoader


def _c_scan(text: str) -> None:
    depth = 0
    for tok in yaml.scan(text, Loader=_CLoader):
        if isinstance(tok, (yaml.AnchorToken, yaml.AliasToken)):
            raise _AliasRefused(f"line {tok.start_mark.line + 1}")
        if isinstance(tok, _OPEN):
            depth += 1
            if depth > _MAX_DEPTH:
                raise RecursionError
        elif isinstance(tok, _CLOSE):
            depth -= 1


# The last parse of each file, keyed by its exact bytes: a sortie's cycle re-reads every card
# and debrief at each step (O(k^2) parses over a 60-card fuel-budgeted sortie, ~13% of its
# time, measured); reading the bytes is cheap, parsing them is not. A hit needs the same bytes,
# so it is what parsing would give; callers get a deep copy (they may change what they read).
_PARSED: dict[str, tuple[bytes, Any]] = {}
_PARSED_SIZE = 1024


def read_yaml(path: str | Path, limit: int = MAX_YAML_BYTES) -> Any:
    """Parse a YAML file through the bounds above; every problem is a one-line ConfigError."""
    data = read_bounded(path, limit)
    where = os.path.abspath(path)
    hit = _PARSED.get(where)
    if hit is not None and hit[0] == data:
        return copy.deepcopy(hit[1])
    parsed = _parse_yaml(path, data)
    _PARSED.pop(where, None)
    _PARSED[where] = (data, copy.deepcopy(parsed))
    if len(_PARSED) > _PARSED_SIZE:
        _PARSED.pop(next(iter(_PARSED)))
    return parsed


def _parse_yaml(path: str | Path, data: bytes) -> Any:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not a text file (not UTF-8 at byte {e.start})") from None
    try:
        if _CLoader is not None:
            return _c_load(text)
        return yaml.load(text, Loader=_NoAliasLoader)  # noqa: S506 - a SafeLoader subclass
    except _AliasRefused as e:
        raise ConfigError(
            f"{path}: YAML anchors/aliases (& and *) are not accepted, {e} "
            "(ftplan never writes them; hand-edited?)"
        ) from None
    except RecursionError:
        raise ConfigError(f"{path}: YAML nested too deeply") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{path}: not valid YAML{at}") from None
