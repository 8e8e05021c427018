"""The cockpit: a Textual TUI for the test director (`ftplan fly DIR` without --no-tui)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ftplan.tui.app import CockpitApp, run_cockpit

__all__ = ["CockpitApp", "run_cockpit"]


def __getattr__(name: str) -> Any:
    # Lazy: importing ftplan.tui must not pull in Textual for the headless CLI paths.
    if name in __all__:
        from ftplan.tui import app

        return getattr(app, name)
    raise AttributeError(name)
