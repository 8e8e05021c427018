"""`ftplan sim`: the stand-in (or a flight-test replay) as a process that looks like X-Plane."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ftplan.cli.base import _friendly, app, out
from ftplan.core.errors import SortieError
from ftplan.sortie.lock import sortie_lock

# --------------------------------------------------------------------------- sim


@app.command()
@_friendly
def sim(
    sortie_dir: Annotated[
        Path | None,
        typer.Argument(
            help="Fly this sortie's next card (default: the three baseline cards).",
            show_default=False,
        ),
    ] = None,
    host: Annotated[str, typer.Option(help="Where to send X-Plane DATA packets.")] = "127.0.0.1",
    port: Annotated[
        int, typer.Option(min=1, max=65535, help="UDP port of the listener (ftplan fly --port).")
    ] = 49003,
    realtime: Annotated[
        float,
        typer.Option(min=0.0, help="Speed vs the wall clock (1 = real time, 0 = flat out)."),
    ] = 1.0,
    seed: Annotated[int, typer.Option(help="Pilot noise seed.")] = 0,
    config: Annotated[Path | None, typer.Option(help="Settings file.")] = None,
    hold_after: Annotated[
        float | None,
        typer.Option(help="Seconds of level flight after the last card (default: until Ctrl-C)."),
    ] = None,
    replay: Annotated[
        Path | None,
        typer.Option(
            help="Instead of the stand-in, send this flight-test CSV's events (with --map) "
            "at their own rate."
        ),
    ] = None,
    map_file: Annotated[Path | None, typer.Option("--map", help="Import map for --replay.")] = None,
    events: Annotated[
        str | None, typer.Option(help="With --replay: comma-separated event tags.")
    ] = None,
) -> None:
    """Run the JSBSim F-16 stand-in as a standalone process that looks like X-Plane.

    It flies cards and streams DATA packets to HOST:PORT for `ftplan fly --source xplane`
    (or the cockpit) to record. With `--replay CSV --map MAP` it sends recorded flight-test
    data instead.
    """
    from ftplan.cycle import next_card
    from ftplan.settings import load_settings
    from ftplan.sim import serve
    from ftplan.sim.truths import NOMINAL, sortie_truth
    from ftplan.sortie.folder import Sortie

    if replay is not None or map_file is not None:
        _replay(replay, map_file, events, host, port, realtime)
        return
    if sortie_dir is not None:
        with sortie_lock(sortie_dir, "sim"):  # next_card may write the card
            sortie = Sortie.load(sortie_dir)
            settings = sortie.settings
            cards = [next_card(sortie).maneuver]
        truth = sortie_truth(sortie)  # the aircraft the sortie is flown on
    else:
        settings = load_settings(config)
        cards = list(settings.baseline)
        truth = NOMINAL
    out.print(f"stand-in: flying {len(cards)} card(s), sending to {host}:{port} at {realtime:g}x")
    try:
        serve(
            cards,
            host=host,
            port=port,
            realtime=realtime or None,
            seed=seed,
            settings=settings,
            on_event=lambda msg: out.print(msg, markup=False),
            hold_after_s=hold_after,
            truth=truth,
        )
    except KeyboardInterrupt:
        out.print("stand-in stopped")


def _replay(
    csv_file: Path | None,
    map_file: Path | None,
    events: str | None,
    host: str,
    port: int,
    realtime: float,
) -> None:
    from ftplan.importer.replay import replay

    if csv_file is None or map_file is None:
        raise SortieError("--replay CSV and --map MAP go together")
    wanted = None if events is None else [e.strip() for e in events.split(",") if e.strip()]
    speed = "flat out" if not realtime else f"{realtime:g}x"
    out.print(
        f"replay: {csv_file} to {host}:{port} at {speed}, X-Plane 11 DATA layout (record it "
        "with `ftplan fly --source xplane --xplane 11`)",
        markup=False,
    )
    try:
        replay(csv_file, map_file, host, port, wanted, realtime or None,
               on_event=lambda msg: out.print(msg, markup=False))  # fmt: skip
    except KeyboardInterrupt:
        out.print("replay stopped")
