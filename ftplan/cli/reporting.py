"""Results: `ftplan report`, `campaign` (fly many sorties, then report) and `export`."""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Annotated, Any

import typer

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
)
from ftplan.cli.flight_test import _report_short_period, _report_validation

# --------------------------------------------------------------------------- report / campaign


@app.command()
@_friendly
def report(
    sortie_dirs: Annotated[
        list[Path],
        typer.Argument(
            help="Sortie folders, or folders of sorties (a campaign's OUT).", show_default=False
        ),
    ],
    json_out: JsonFlag = False,
    figures: Annotated[
        Path | None,
        typer.Option(help="Write cumulative_dU.png and .svg (±1σ bands) into this folder."),
    ] = None,
    validate: Annotated[
        bool,
        typer.Option(
            "--validate",
            help="Leave-one-event-out: fit on all maneuvers but one, predict its measured Cm "
            "(GP vs linear least squares); a figure per maneuver in --figures or DIR/validation.",
        ),
    ] = False,
    short_period: Annotated[
        bool,
        typer.Option(
            "--short-period",
            help="ω_sp, ζ_sp at the 21 historical T-38 conditions from the GP's and the linear "
            "model's derivatives; RMSE against history and short_period.png (--figures or "
            "DIR/validation).",
        ),
    ] = False,
    derivatives: Annotated[
        bool,
        typer.Option(
            "--derivatives",
            help="Cm_α, Cm_δe, Cm_q̂ and static margin ±2σ along the 1 g trim line per Mach "
            "(truth beside them on the stand-in); plots go into --figures.",
        ),
    ] = False,
) -> None:
    """Per-maneuver table of one sortie, or the Table-III summary and Welch tests of many."""
    from ftplan.report import build_report, write_figures

    if validate or short_period:  # both when both are asked (one JSON object with --json)
        both: dict[str, Any] = {}
        if validate:
            both["validation"] = _report_validation(sortie_dirs, figures, json_out)
        if short_period:
            both["short_period"] = _report_short_period(sortie_dirs, figures, json_out)
        if json_out:
            _print_json(both if len(both) > 1 else next(iter(both.values())))
        return
    rep = build_report(sortie_dirs, figures=figures is not None)
    for line in rep.skipped:
        typer.echo(f"ftplan: skipped {line}", err=True)
    paths = write_figures(rep.summary, figures) if figures is not None else []
    # --- takehome (issue 11): envelope maps, derivatives with uncertainty
    if figures is not None:
        from ftplan.report.envelopes import write_report_envelopes

        paths += write_report_envelopes(sortie_dirs, rep, figures)
    derivs: list[dict[str, Any]] = []
    if derivatives:
        from ftplan.evaluation.stability import (
            derivatives_for,
            render_table,
            write_derivative_figures,
        )

        derivs = derivatives_for(sortie_dirs, [])
        for d in derivs if figures is not None else []:
            paths += write_derivative_figures(d, figures)
    # --- end takehome
    if json_out:
        extra = {"derivatives": derivs} if derivatives else {}
        _print_json({**rep.summary, **extra, "figures": [str(p) for p in paths]})
        return
    for r in rep.renderables():
        out.print(r)
    for d in derivs:
        out.print(render_table(d))
    for p in paths:
        out.print(f"figure: {p}", markup=False)


@app.command()
@_friendly
def campaign(
    out_dir: Annotated[
        Path, typer.Argument(help="Folder for the sorties and the report.", show_default=False)
    ],
    policies: Annotated[str, typer.Option(help="Comma-separated policies.")] = "mcts,greedy,fixed",
    runs: Annotated[int, typer.Option(min=1, help="Sorties per policy.")] = 8,
    workers: Annotated[
        int | None,
        typer.Option(min=1, help="Worker processes (default: one per core)."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Run r uses pilot/planner seed SEED + r.")] = 0,
    planner_maneuvers: Annotated[
        int | None,
        typer.Option(min=0, help="Planner maneuvers per sortie (default: the config's, 7)."),
    ] = None,
    config: Annotated[Path | None, typer.Option(help="Settings file.")] = None,
    profiles: Annotated[
        str,
        typer.Option(
            help="Comma-separated settings profiles (configs/profiles/), e.g. paper,ftplan."
        ),
    ] = "ftplan",
    fuel_budget: FuelBudgetOpt = None,
    fuel_reserve: FuelReserveOpt = None,
    fuel_budgets: Annotated[
        str | None,
        typer.Option(
            help="Several sortie kinds on the same seeds in one report: comma-separated fuel "
            "budgets in lb, `none` for the count-limited sortie, e.g. none,1500.",
            show_default=False,
        ),
    ] = None,
    truths: Annotated[
        str | None,
        typer.Option(
            help="Fly every cell on each of these stand-in aerodynamics (configs/truths/), "
            "e.g. nominal,cmq-minus30; folders and report groups name the truth.",
            show_default=False,
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Run the sorties on a Dask cluster: 'local' (a LocalCluster of --workers "
            "processes) or a scheduler address tcp://HOST:8786 (needs the `cluster` extra).",
            show_default=False,
        ),
    ] = None,
    program: Annotated[
        bool,
        typer.Option(
            "--program",
            help="Each run of each policy is one whole program (sorties until the spec is met "
            "or --max-sorties), OUT/<profile>-[<truth>-]<policy>-<run>/; the report compares "
            "fuel-to-spec and sorties-to-spec.",
        ),
    ] = False,
    max_sorties: Annotated[
        int | None,
        typer.Option(help="--program: sorties per program at most (default 10).", min=1),
    ] = None,
    spec: Annotated[
        Path | None,
        typer.Option(help="--program: the spec file (default: configs/spec/default.yaml)."),
    ] = None,
    json_out: JsonFlag = False,
) -> None:
    """Fly closed-loop sorties on the stand-in in parallel worker processes, then report.

    Each sortie is 3 baseline + K planned maneuvers with the transitions between them and
    pilot noise seeded per run (run r of every policy uses seed SEED + r).

    The sorties run in a process pool, or with --scheduler on a Dask cluster (workers need the
    same ftplan installed and OUT on a shared disk at the same path). A sortie whose worker dies
    fails alone and is reported; run the same command again to fly it from the start with its
    seed. Sorties already complete in OUT are kept, so a campaign can be resumed.

    With --program every run is a whole program instead (`ftplan program`), resumed where it
    stopped when the same command runs again.
    """
    if program or max_sorties is not None or spec is not None:
        from ftplan.cli.program_campaign import program_campaign

        program_campaign(
            out_dir, program=program, policies=policies, runs=runs, workers=workers, seed=seed,
            planner_maneuvers=planner_maneuvers, config=config, profiles=profiles,
            fuel_budget=fuel_budget, fuel_reserve=fuel_reserve, fuel_budgets=fuel_budgets,
            truths=truths, scheduler=scheduler, max_sorties=max_sorties, spec=spec,
            json_out=json_out,
        )  # fmt: skip
        return
    from ftplan.campaign.run import parse_fuel_budgets, parse_policies, run_campaign
    from ftplan.report import build_report, write_figures
    from ftplan.settings import parse_profiles

    pols = parse_policies(policies)
    profs = parse_profiles(profiles)
    budgets = None if fuel_budgets is None else parse_fuel_budgets(fuel_budgets)
    zoo = None
    if truths is not None:
        from ftplan.sim.truths import parse_truths

        zoo = parse_truths(truths)
    from ftplan.cli.campaign_progress import CampaignProgress

    t0 = time.monotonic()
    total = runs * len(pols) * len(profs) * len(budgets or [None]) * len(zoo or [None])
    with err.status("flying sorties ...") as st, contextlib.ExitStack() as stack:
        executor = None
        if scheduler is not None:  # issue 11: Dask; workers get absolute paths
            from ftplan.campaign.cluster import dask_executor

            st.update(f"connecting to {scheduler} ...")
            executor = stack.enter_context(dask_executor(scheduler, workers))
            out_dir, config = out_dir.resolve(), config and config.resolve()
        where = (
            f"on {scheduler}"
            if scheduler
            else f"in {min(workers or os.cpu_count() or 1, total)} processes"
        )
        # a sortie takes a minute or more: say what is going on long before the first ends
        progress = stack.enter_context(
            CampaignProgress(st, out_dir, f"{total} sorties {where}", total, not err.is_terminal)
        )
        result = run_campaign(
            out_dir,
            pols,
            runs,
            workers=workers,
            seed=seed,
            planner_maneuvers=planner_maneuvers,
            config=config,
            executor=executor,
            progress=progress.finished,
            profiles=profs,
            fuel_budget_lb=fuel_budget,
            fuel_reserve_lb=fuel_reserve,
            fuel_budgets=budgets,
            truths=zoo,
        )
    wall = time.monotonic() - t0
    for name, msg in result.failures:  # typer.echo: rich would wrap a long path mid-message
        typer.echo(f"ftplan: sortie {name} failed: {' '.join(msg.split())}", err=True)
    rep = build_report(result.sortie_dirs, figures=True)
    figs = write_figures(rep.summary, out_dir / "figures")
    from ftplan.report.envelopes import write_report_envelopes  # issue 11

    figs += write_report_envelopes(result.sortie_dirs, rep, out_dir / "figures")
    result.write_reports(rep, wall)
    if json_out:
        _print_json(
            {
                **rep.summary,
                "wall_s": wall,
                "failures": result.failures,
                "figures": [str(p) for p in figs],
            }
        )
    else:
        for r in rep.renderables():
            out.print(r)
        out.print(
            f"{len(result.sortie_dirs)} sorties in {wall:.0f} s; figures in {out_dir / 'figures'}"
        )
    if result.failures:
        raise typer.Exit(1)


# --------------------------------------------------------------------------- export (issue 11)


@app.command()
@_friendly
def export(
    sortie_dir: SortieDir,
    out_file: Annotated[Path, typer.Argument(help="The file to write.", show_default=False)],
    fmt: Annotated[
        str | None,
        typer.Option(
            "--format",
            help="parquet | hdf5 | csv (default: from OUT's suffix .parquet, .h5/.hdf5, .csv).",
            show_default=False,
        ),
    ] = None,
    force: Annotated[bool, typer.Option(help="Replace OUT if it exists.")] = False,
) -> None:
    """Every recorded maneuver's telemetry in one table for your own tools: a maneuver/event
    column, the card's parameters, units, the sortie's metadata, and an IRIG day-of-year time
    beside seconds. Parquet and HDF5 need the `export` extra (pyarrow, h5py)."""
    from ftplan.sortie.export import export_sortie

    path = export_sortie(sortie_dir, out_file, fmt, force=force)
    out.print(f"wrote {path}", markup=False)
