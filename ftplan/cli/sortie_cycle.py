"""The sortie cycle: new, status, fly, update, fit-baseline, plan."""

from __future__ import annotations

import contextlib
import math
import sys
from pathlib import Path
from typing import Annotated

import typer

from ftplan.cli import fly_options as fo
from ftplan.cli.base import (
    FuelBudgetOpt,
    FuelReserveOpt,
    JsonFlag,
    SortieDir,
    _friendly,
    _print_json,
    app,
    err,
    out,
    print_card,
    print_rows,
)
from ftplan.cli.headless import _fly_sim_headless, _fly_xplane_headless
from ftplan.cli.signals import stop_signals_as_interrupt
from ftplan.core.errors import SortieError
from ftplan.sortie.lock import sortie_lock

# --------------------------------------------------------------------------- new / status


@app.command()
@_friendly
def new(
    sortie_dir: SortieDir,
    policy: Annotated[
        str,
        typer.Option(
            help="Planner for the cards after the baseline: mcts, lookahead, greedy or fixed.",
        ),
    ] = "mcts",
    config: Annotated[
        Path | None, typer.Option(help="Settings file (default: configs/ftplan.yaml).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Planner (and stand-in pilot) seed.")] = 0,
    source: Annotated[
        str, typer.Option(help="Where it will be flown: xplane or sim (the JSBSim stand-in).")
    ] = "xplane",
    profile: Annotated[
        str,
        typer.Option(help="Settings profile from configs/profiles/: ftplan (default) or paper."),
    ] = "ftplan",
    fuel_budget: FuelBudgetOpt = None,
    fuel_reserve: FuelReserveOpt = None,
    truth: Annotated[
        str,
        typer.Option(help="With --source sim: the stand-in's aerodynamics (configs/truths/)."),
    ] = "nominal",
    json_out: JsonFlag = False,
) -> None:
    """Create a sortie folder with a snapshot of the settings; its first card is baseline 1."""
    from ftplan.cycle import next_card
    from ftplan.settings import load_settings, with_fuel_budget
    from ftplan.sortie.folder import Sortie

    if source not in ("xplane", "sim"):  # "import" sorties are made by `ftplan import`
        raise SortieError(f"--source: {source!r} is not one of xplane, sim")
    settings = with_fuel_budget(load_settings(config, profile=profile), fuel_budget, fuel_reserve)
    aircraft = None
    if truth != "nominal":
        if source != "sim":
            raise SortieError("--truth: only the stand-in (--source sim) has another aircraft")
        from ftplan.sim.truths import load_truth

        aircraft = load_truth(truth)
    sortie = Sortie.create(sortie_dir, policy, settings, seed=seed, source=source, truth=aircraft)
    card = next_card(sortie)
    if json_out:
        _print_json(
            {
                "sortie": str(sortie.path),
                "policy": policy,
                "profile": profile,
                "next_card": card.to_dict(),
            }
        )
        return
    out.print(
        f"created sortie [b]{sortie.path}[/] (policy {policy}, profile {profile}, seed {seed}, "
        f"{source})"
    )
    print_card(sortie, card)
    out.print(f"next: [b]{sortie.next_command()}[/]")


@app.command()
@_friendly
def status(sortie_dir: SortieDir, json_out: JsonFlag = False) -> None:
    """Phase, the next command and the cards flown so far."""
    from ftplan.cycle import status as sortie_status
    from ftplan.sortie.folder import Sortie

    sortie = Sortie.load(sortie_dir)
    st = sortie_status(sortie)
    if json_out:
        _print_json(st.to_dict())
        return
    for note in sortie.settings.notes:  # e.g. a retired key in an older config snapshot
        out.print(f"note: {note}", markup=False)
    out.print(
        f"sortie [b]{st.name}[/]  policy {st.policy}  profile {st.profile}  source {st.source}"
    )
    out.print(
        f"baseline {st.baseline_done}/{st.baseline_total}, "
        f"planned {st.planned_done}/{st.planned_total}, phase [b]{st.phase}[/]"
    )
    for line in st.cards:
        out.print(f"  {line}", markup=False)
    if sortie.info.prior or not sortie.info.baseline:  # a program's sortie (ftplan/program/)
        prog = sortie.path.parent.parent
        out.print(
            f"program {prog}: sortie {sortie.name}, belief from {len(sortie.info.prior)} "
            f"earlier sorties' data (`ftplan program status {prog}`)",
            markup=False,
        )
    out.print(f"next: [b]{st.next_command}[/]")


# --------------------------------------------------------------------------- fly


@app.command()
@_friendly
def fly(
    sortie_dir: SortieDir,
    source: fo.Source = None,
    no_tui: fo.NoTui = False,
    port: fo.Port = 49003,
    host: fo.Host = "0.0.0.0",
    allow_from: fo.AllowFrom = None,
    duration: fo.Duration = None,
    force: fo.Force = False,
    realtime: fo.Realtime = None,
    json_out: fo.Json = False,
    xplane: fo.XPlane = "auto",
    rref: fo.Rref = None,
) -> None:
    """Record the next card's maneuver (the three baseline cards come first)."""
    from ftplan.cycle import require_fly
    from ftplan.sortie.folder import Sortie

    # before anything is recorded: --duration -5 or nan used to save an empty recording that
    # then blocked the card until `fly --force`
    for flag, value in (("--duration", duration), ("--realtime", realtime)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise SortieError(f"{flag}: must be a positive number, got {value:g}")
    if 0 < port < 1024:  # X-Plane never sends there; as root it bound and waited forever
        raise SortieError(f"--port: {port} is a privileged system port; use 0 or 1024-65535")
    sortie = Sortie.load(sortie_dir)
    sortie.require_flyable()
    src = source or sortie.source
    if src not in ("xplane", "sim"):
        raise SortieError(f"--source: {src!r} is not one of xplane, sim")
    from ftplan.telemetry.xpversion import CHOICES

    if xplane not in CHOICES:
        raise SortieError(f"--xplane: {xplane!r} is not one of {', '.join(CHOICES)}")
    if rref is not None and src != "xplane":
        raise SortieError("--rref: only with --source xplane")
    # The cockpit handles every phase itself (reopens on an unaccepted debrief, runs a due
    # fit-baseline or plan), so it opens before the headless phase checks.
    if not no_tui:
        from ftplan.tui.app import run_cockpit

        code = run_cockpit(
            sortie_dir,
            source=src,
            host=host,
            port=port,
            allow_from=allow_from,
            speed=realtime or 1.0,
            force=force,
            xplane=xplane,
            rref=rref,
        )
        raise typer.Exit(code)
    # SIGTERM / SIGHUP save the recording as Ctrl-C does (cli/signals.py)
    with sortie_lock(sortie.path, "fly"), stop_signals_as_interrupt():
        require_fly(sortie, force)
        # with --json the readout goes to stderr and stdout carries only the JSON
        with contextlib.redirect_stdout(sys.stderr) if json_out else contextlib.nullcontext():
            if src == "sim":
                summary = _fly_sim_headless(sortie, realtime, force)
            else:
                summary = _fly_xplane_headless(
                    sortie, host, port, allow_from, duration, force, xplane, rref
                )
    if json_out:
        _print_json(summary)


# --------------------------------------------------------------------------- update / fit / plan


@app.command()
@_friendly
def update(
    sortie_dir: SortieDir,
    json_out: JsonFlag = False,
    accept_partial: Annotated[
        bool,
        typer.Option(
            "--accept-partial",
            help="Ingest a recording that is incomplete (peaks not reached, cut short, gaps, "
            "implausible rows dropped); the debrief records what was accepted.",
        ),
    ] = False,
) -> None:
    """Ingest the newest maneuver (GP posterior update, no refit) and write its debrief."""
    from ftplan.cycle import update as do_update
    from ftplan.sortie.folder import Sortie

    with sortie_lock(sortie_dir, "update"):
        sortie = Sortie.load(sortie_dir)
        d = do_update(sortie, accept_partial=accept_partial)
    if json_out:
        _print_json(d.to_dict())
        return
    from ftplan.presentation import belief_rows, flight_rows
    from ftplan.presentation.gaps import recorded_gaps

    out.print(f"[b]debrief {d.index:02d}[/] {d.kind}: {d.label}")
    gaps = recorded_gaps(sortie, d.index)
    print_rows([*flight_rows(d, gaps), *belief_rows(d)], label_width=12)
    out.print(f"next: [b]{sortie.next_command()}[/]")


@app.command("fit-baseline")
@_friendly
def fit_baseline(sortie_dir: SortieDir, json_out: JsonFlag = False) -> None:
    """After the three baseline maneuvers: fit lift/fuel/trim and the GP; freeze hyperparameters."""
    from ftplan.cycle import fit_baseline as do_fit
    from ftplan.sortie.folder import Sortie

    with sortie_lock(sortie_dir, "fit-baseline"):
        sortie = Sortie.load(sortie_dir)
        with err.status("fitting the aero models and GP hyperparameters ..."):
            f = do_fit(sortie)
    if json_out:
        _print_json(f)
        return
    from ftplan.presentation import fit_rows

    out.print("[b]fit-baseline[/]")
    print_rows(fit_rows(f), label_width=12)
    out.print(f"next: [b]{sortie.next_command()}[/]")


@app.command()
@_friendly
def plan(sortie_dir: SortieDir, json_out: JsonFlag = False) -> None:
    """Run the sortie's policy and write the next card with its rationale."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    from ftplan.core.fileio import read_mapping
    from ftplan.cycle import plan as do_plan
    from ftplan.sortie.folder import Sortie

    with sortie_lock(sortie_dir, "plan"):
        sortie = Sortie.load(sortie_dir)
        with Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=err,
            transient=True,
            # off a terminal the bar is noise, and its closing newline would precede an error line
            disable=not err.is_terminal,
        ) as bar:
            task = bar.add_task(f"{sortie.policy}: simulations", total=None)

            def progress(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total)

            card = do_plan(sortie, progress=progress)
    if card is None:  # a fuel-budgeted sortie whose next card no longer fits
        end = read_mapping(sortie.end_path)
        if json_out:
            _print_json({"ended": end})
            return
        out.print(
            f"fuel budget spent: {end['burned_lb']:.0f} of {end['budget_lb']:.0f} lb burned "
            f"(reserve {end['reserve_lb']:.0f} lb); the next card needs "
            f"{end['next_card_needs_lb']:.0f} lb: sortie complete",
            markup=False,
        )
        out.print(f"next: [b]{sortie.next_command()}[/]")
        return
    if json_out:
        pruned = (sortie.model.rationale(card.index) or {}).get("pruned")
        _print_json({**card.to_dict(), **({"pruned": pruned} if pruned else {})})
        return
    print_card(sortie, card)
    out.print(f"next: [b]{sortie.next_command()}[/]")
