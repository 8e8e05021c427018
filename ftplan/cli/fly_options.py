"""The options of `ftplan fly`, one named type each (as `SortieDir` in cli/base.py), so the
command's signature reads as a list of what it takes."""

from __future__ import annotations

from typing import Annotated

import typer

_REALTIME = (
    "Stand-in speed vs the wall clock (1 = real time; default: as fast as possible headless, "
    "real time in the cockpit)."
)
_DURATION = (
    "Stop recording after this many seconds of data (default: the card's duration plus 5 s "
    "for the pilot to start)."
)
# X-Plane version and RREF (issue 14): telemetry/xpconnect.py does the work
_XPLANE = (
    "X-Plane version whose channel map decodes the telemetry: 11, 12, or auto (ask the "
    "simulator). Telemetry that does not fit the map is refused, not recorded."
)
_RREF = (
    "Subscribe every channel over RREF from X-Plane at HOST[:PORT] (port 49000 by default), or "
    "'auto' to find it by its beacon; no Data Output rows to tick."
)
_SOURCE = "xplane (listen for X-Plane UDP) or sim (fly the JSBSim stand-in)."
_PORT = "UDP port to listen on (X-Plane's data output destination)."
_FORCE = "Fly the card again: the unprocessed recording is moved aside, not lost."

Source = Annotated[str | None, typer.Option(help=_SOURCE)]
NoTui = Annotated[bool, typer.Option("--no-tui", help="Record headless with a console readout.")]
Port = Annotated[int, typer.Option(min=0, max=65535, help=_PORT)]
Host = Annotated[str, typer.Option(help="Address to listen on.")]
AllowFrom = Annotated[
    list[str] | None,
    typer.Option("--allow-from", help="Accept telemetry only from this sender (repeatable)."),
]
Duration = Annotated[float | None, typer.Option(help=_DURATION)]
Force = Annotated[bool, typer.Option(help=_FORCE)]
Realtime = Annotated[float | None, typer.Option(help=_REALTIME)]
Json = Annotated[
    bool, typer.Option("--json", help="With --no-tui: print the recording summary as JSON.")
]
XPlane = Annotated[str, typer.Option(help=_XPLANE)]
Rref = Annotated[str | None, typer.Option(help=_RREF)]
