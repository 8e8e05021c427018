"""The `ftplan` command line: thin Typer wrappers over ftplan.cycle, campaign and report.

A sortie goes: new -> [fly -> update] x 3 baseline -> fit-baseline -> [plan -> fly -> update]
x 7 -> report. `ftplan status DIR` always says which command comes next. Every user-facing
problem is one line on stderr and a non-zero exit code.
"""

from __future__ import annotations

from ftplan.cli.base import _print_json, app

# Importing a command module registers its commands: `ftplan --help` lists them in this order.
# isort: off
from ftplan.cli import sortie_cycle, flight_test, reporting, standin, program  # noqa: F401
# isort: on

__all__ = ["_print_json", "app", "main"]


def main() -> None:  # pragma: no cover - console entry point alternative
    app()
