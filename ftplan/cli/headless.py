"""`ftplan fly --no-tui`: record one card headless on the stand-in or from X-Plane."""

from __future__ import annotations

import time
from typing import Any

import typer

from ftplan.cli.base import out, print_card


def _fly_sim_headless(sortie: Any, realtime: float | None, force: bool) -> Any:
    from ftplan.cycle import next_card
    from ftplan.sources import StandInSource, make_standin

    print_card(sortie, next_card(sortie))
    out.print("flying it on the stand-in (transition, then the recorded porpoise) ...")
    t0 = time.monotonic()
    with StandInSource(make_standin(sortie), realtime=realtime) as source:
        summary = source.record_card(sortie, force=force)
    out.print(
        f"recorded {summary.frames} frames, {summary.duration_s:.1f} s of data in "
        f"{time.monotonic() - t0:.1f} s → {sortie.path / summary.path}"
    )
    out.print(f"next: [b]ftplan update {sortie.path}[/]")
    return summary


def _fly_xplane_headless(
    sortie: Any,
    host: str,
    port: int,
    allow_from: list[str] | None,
    duration: float | None,
    force: bool,
    xplane: str = "auto",
    rref: str | None = None,
) -> Any:
    from ftplan.cycle import next_card
    from ftplan.presentation import number
    from ftplan.sources import XPlaneSource
    from ftplan.telemetry.listener import open_to_all_warning

    card = next_card(sortie)
    limit = duration if duration is not None else card.expected_duration_s + 5.0

    def tick(rec: Any, latest: dict[str, float], link: Any) -> None:
        for line in source.notes():  # which X-Plane map, what in it is unconfirmed
            out.print(f"  {line}", markup=False, soft_wrap=True)
        out.print(
            f"  t {rec.elapsed_s:5.1f} s  frames {rec.frames:4d}  link {link.summary()}  "
            f"Nz {number(latest.get('nz_g'), '+.2f')}  M {number(latest.get('mach'), '.3f')}  "
            f"alt {number(latest.get('alt_ft'), '.0f')} ft",
            markup=False,
            soft_wrap=True,  # one line per tick: a terminal folds it, Rich never breaks it
        )

    ac = sortie.settings.aircraft
    with XPlaneSource(host, port, allow_from, xplane=xplane, rref=rref, aircraft=ac) as source:
        warning = open_to_all_warning(host, allow_from)  # once listening: an error comes first
        if warning:
            typer.echo(f"ftplan: warning: {warning}", err=True)
        print_card(sortie, card)
        to = source.rref_to
        via = f"RREF from {to[0]}:{to[1]}" if to else "DATA"
        out.print(
            f"recording {via} on UDP {host}:{source.port} for {limit:.0f} s of data; Ctrl-C "
            "stops and saves what it has",
            markup=False,
        )
        summary = source.record_card(sortie, force=force, limit_s=limit, on_tick=tick)
    out.print(
        f"saved {summary.frames} frames ({summary.duration_s:.1f} s) → {sortie.path / summary.path}"
    )
    if summary.frames < 2:
        out.print(
            "[yellow]almost nothing was received: is X-Plane's data output set to this "
            f"machine, port {port}? Fly again with --force[/]"
        )
    else:
        out.print(f"next: [b]ftplan update {sortie.path}[/]")
    return summary
