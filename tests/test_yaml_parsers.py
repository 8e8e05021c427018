"""libyaml's parser (boundedio's fast path) reads every file ftplan writes exactly as the
pure-Python loader does, and keeps its refusals (aliases, deep nesting, bad YAML)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from ftplan.core import boundedio
from ftplan.core.boundedio import _NoAliasLoader, _parse_yaml
from ftplan.core.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
needs_libyaml = pytest.mark.skipif(boundedio._CLoader is None, reason="PyYAML without libyaml")


@needs_libyaml
def test_the_c_parser_reads_ftplans_files_as_the_python_one_does() -> None:
    files = sorted((ROOT / "sorties" / "example").rglob("*.yaml")) + sorted(
        (ROOT / "configs").rglob("*.yaml")
    )
    assert len(files) > 40
    for f in files:
        data = f.read_bytes()
        assert _parse_yaml(f, data) == yaml.load(data.decode(), Loader=_NoAliasLoader), f  # noqa: S506


@pytest.mark.parametrize("fast", [True, False])
@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: &x [1, 2]\nb: *x\n", "anchors/aliases .* line 1"),
        ("k: 1\nm: !!str &a v\n", "anchors/aliases .* line 2"),
        ("[" * 3000 + "]" * 3000, "nested too deeply"),
        (
            "a:\n" + "".join("  " * i + f"b{i}:\n" for i in range(1, 300)) + "  " * 300 + "c: 1\n",
            "nested too deeply",
        ),
        ("a: [1, 2\n", "not valid YAML at line 2"),
    ],
)
def test_refusals_are_the_same_with_either_parser(fast, text, message, monkeypatch) -> None:
    if fast and boundedio._CLoader is None:
        pytest.skip("PyYAML without libyaml")
    if not fast:
        monkeypatch.setattr(boundedio, "_CLoader", None)
    with pytest.raises(ConfigError, match=message):
        _parse_yaml("f.yaml", text.encode())
