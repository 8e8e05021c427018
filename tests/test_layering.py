"""The layer contract: each package of ftplan lists what it may import, and every module keeps
to it (module-level, function-level and TYPE_CHECKING imports alike). The rooms, bottom up,
follow the data flow of docs/architecture.md; a new dependency is a change to this table."""

from __future__ import annotations

import ast
import subprocess
import sys
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "ftplan"

# room -> the rooms it may import. A room is a package (ftplan/<name>/) or, for the card type
# that settings need below the rest of maneuvers/, one module. The package face
# (ftplan/__init__.py, its version) counts as core.
MAY_IMPORT: dict[str, set[str]] = {
    "core": set(),
    "maneuvers.card": {"core"},
    "settings": {"core", "maneuvers.card"},
    "telemetry": {"core", "settings"},
    "aero": {"core", "settings"},
    "belief": {"core", "settings"},
    "maneuvers": {"core", "maneuvers.card", "settings", "aero"},
    "sim": {"core", "maneuvers.card", "settings", "telemetry", "belief", "maneuvers"},
    "sortie": {
        "core", "maneuvers.card", "settings", "telemetry", "aero", "belief", "maneuvers", "sim",
    },
    "planners": {"core", "maneuvers.card", "settings", "aero", "belief", "maneuvers"},
    "evaluation": {"core", "settings", "telemetry", "aero", "belief", "sim", "sortie"},
    "presentation": {"core", "telemetry", "belief", "sortie", "planners"},
    "report": {"core", "sortie", "evaluation", "presentation"},
    "cycle": {
        "core", "settings", "telemetry", "aero", "belief", "maneuvers", "sortie", "planners",
        "evaluation", "presentation",
    },
    "sources": {"core", "settings", "telemetry", "sim", "sortie", "cycle"},
    "importer": {"core", "maneuvers.card", "settings", "telemetry", "sim", "sortie"},
    "campaign": {"core", "settings", "sim", "sortie", "cycle", "sources"},
    "program": {
        "core", "settings", "telemetry", "aero", "belief", "maneuvers", "maneuvers.card", "sim",
        "sortie", "planners", "evaluation", "presentation", "cycle", "sources", "campaign",
    },
    "tui": {
        "core", "maneuvers.card", "settings", "maneuvers", "telemetry", "sim", "sortie",
        "presentation", "cycle", "sources", "program",
    },
    "cli": {
        "core", "settings", "telemetry", "sim", "sortie", "evaluation", "presentation",
        "report", "cycle", "sources", "importer", "campaign", "program", "tui",
    },
    "bench": {
        "core", "maneuvers.card", "settings", "telemetry", "aero", "belief", "maneuvers", "sim",
        "planners",
    },
}  # fmt: skip
LOOSE_MODULES_MAX = 6  # issue 21: only the package's face may sit loose in ftplan/


def room_of(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__version__":
        return "core"
    if parts[1:3] == ["maneuvers", "card"]:
        return "maneuvers.card"
    return parts[1]


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out.append((".".join(parts), path))
    return out


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every ftplan import in the file, wherever it stands."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "ftplan":  # from ftplan import cycle
                out += [(node.lineno, f"ftplan.{a.name}") for a in node.names]
            elif node.module.startswith("ftplan."):
                out.append((node.lineno, node.module))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.startswith("ftplan.")]
    return out


MODULES = _modules()


def test_the_contract_has_no_circle() -> None:
    try:
        order = list(TopologicalSorter(MAY_IMPORT).static_order())
    except CycleError as e:  # pragma: no cover - the message names the circle
        pytest.fail(f"the layer contract has a circle: {e.args[1]}")
    assert set(order) == set(MAY_IMPORT)


def test_every_module_is_in_a_room_of_the_contract() -> None:
    loose = [m for m, p in MODULES if p.parent == PACKAGE]
    assert len(loose) <= LOOSE_MODULES_MAX, loose
    rooms = {room_of(m) for m, p in MODULES if p.parent != PACKAGE}
    assert rooms - set(MAY_IMPORT) == set(), "packages the contract does not list"


@pytest.mark.parametrize(("module", "path"), MODULES, ids=[m for m, _ in MODULES])
def test_module_imports_only_what_its_room_may(module: str, path: Path) -> None:
    room = room_of(module)
    allowed = MAY_IMPORT[room] | {room}
    if "maneuvers" in allowed:  # the card type is a part of maneuvers/
        allowed.add("maneuvers.card")
    bad = [
        f"{path.name}:{line} imports {target} ({room_of(target)})"
        for line, target in _imports(path)
        if room_of(target) not in allowed
    ]
    assert not bad, f"{room} may import only {sorted(allowed)}: " + "; ".join(bad)


def test_the_contract_checker_sees_a_violation(tmp_path: Path) -> None:
    """The checker itself: a settings module importing the sortie folder is caught."""
    f = tmp_path / "bad.py"
    f.write_text("def f():\n    from ftplan.sortie.folder import Sortie\n")
    assert [room_of(t) for _, t in _imports(f)] == ["sortie"]
    assert "sortie" not in MAY_IMPORT["settings"]


@pytest.mark.parametrize(
    ("module", "heavy"),
    [
        ("ftplan.settings", "ftplan.sortie.folder"),
        ("ftplan.sim.f16", "ftplan.sim.trimtable"),  # the table generator sits above the lookup
    ],
)
def test_module_does_not_load_what_it_does_not_need(module: str, heavy: str) -> None:
    code = f"import sys, {module}; print({heavy!r} in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", f"importing {module} loads {heavy}"


# Issue 25 item 4: `ftplan --help` pays for Typer and Rich only; each command imports its science
# when it runs. A prefix stands for the package and every module under it.
CLI_MUST_NOT_LOAD = (
    "numpy", "scipy", "matplotlib", "jsbsim", "textual", "yaml",
    "ftplan.belief", "ftplan.planners", "ftplan.aero", "ftplan.maneuvers", "ftplan.sim",
    "ftplan.presentation", "ftplan.cycle", "ftplan.report", "ftplan.campaign", "ftplan.tui",
)  # fmt: skip


def test_importing_the_cli_loads_no_science() -> None:
    code = (
        "import sys, ftplan.cli\n"
        f"heavy = {CLI_MUST_NOT_LOAD!r}\n"
        "print(' '.join(sorted(m for m in sys.modules "
        "if any(m == h or m.startswith(h + '.') for h in heavy))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == [], "importing ftplan.cli loads " + out.stdout.strip()
