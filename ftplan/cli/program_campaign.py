"""`ftplan campaign OUT --program`: whole programs per run and policy (ftplan/program/campaign.py),
then their report (program/campaign_report.py)."""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path

import typer

from ftplan.cli.base import _print_json, err, out
from ftplan.core.errors import ConfigError


def _check_options(
    program: bool,
    fuel_reserve: float | None,
    fuel_budgets: str | None,
    max_sorties: int | None,
    spec: Path | None,
) -> None:
    """Options that make no sense together: one line, before anything is written."""
    if not program:
        which = "--max-sorties" if max_sorties is not None else "--spec"
        raise ConfigError(f"{which} belongs to a program campaign: add --program")
    if fuel_budgets is not None:
        raise ConfigError(
            "--program with --fuel-budgets: a program campaign flies one sortie kind; give "
            "--fuel-budget LB per sortie (or none: count-limited) and one OUT per kind"
        )
    if fuel_reserve is not None:
        raise ConfigError("--program with --fuel-reserve: set fuel_budget.reserve_lb in --config")


def program_campaign(
    out_dir: Path,
    *,
    program: bool,
    policies: str,
    runs: int,
    workers: int | None,
    seed: int,
    planner_maneuvers: int | None,
    config: Path | None,
    profiles: str,
    fuel_budget: float | None,
    fuel_reserve: float | None,
    fuel_budgets: str | None,
    truths: str | None,
    scheduler: str | None,
    max_sorties: int | None,
    spec: Path | None,
    json_out: bool,
) -> None:
    from ftplan.campaign.run import parse_policies
    from ftplan.cli.campaign_progress import CampaignProgress
    from ftplan.program.campaign import DEFAULT_MAX_SORTIES, prepare_programs, run_programs
    from ftplan.program.campaign_report import (
        report_text,
        summarize,
        write_burn_down,
        write_reports,
    )
    from ftplan.settings import parse_profiles

    _check_options(program, fuel_reserve, fuel_budgets, max_sorties, spec)
    pols = parse_policies(policies)
    profs = parse_profiles(profiles)
    zoo = None
    if truths is not None:
        from ftplan.sim.truths import parse_truths

        zoo = parse_truths(truths)
    if planner_maneuvers == 0:
        raise ConfigError("--planner-maneuvers: a program's sortie needs at least 1 card")
    t0 = time.monotonic()
    with err.status("preparing programs ...") as st, contextlib.ExitStack() as stack:
        executor = None
        if scheduler is not None:  # Dask: workers get absolute paths
            from ftplan.campaign.cluster import dask_executor

            st.update(f"connecting to {scheduler} ...")
            executor = stack.enter_context(dask_executor(scheduler, workers))
            out_dir, config = out_dir.resolve(), config and config.resolve()
            spec = spec and spec.resolve()
        jobs = prepare_programs(
            out_dir, pols, runs, seed=seed, profiles=profs, truths=zoo, spec_file=spec,
            config=config, cards=planner_maneuvers, sortie_fuel_lb=fuel_budget,
            max_sorties=max_sorties or DEFAULT_MAX_SORTIES,
        )  # fmt: skip
        total = len(jobs)
        where = (
            f"on {scheduler}"
            if scheduler
            else f"in {min(workers or os.cpu_count() or 1, total)} processes"
        )
        progress = stack.enter_context(
            CampaignProgress(
                st,
                out_dir,
                f"{total} programs {where}",
                total,
                not err.is_terminal,
                unit="programs",
            )
        )
        result = run_programs(
            out_dir, jobs, workers=workers, executor=executor, progress=progress.finished
        )
    wall = time.monotonic() - t0
    for name, msg in result.failures:
        typer.echo(f"ftplan: program {name} failed: {' '.join(msg.split())}", err=True)
    # in job order; a program whose worker was lost has no entry (its failure is listed)
    entries = [result.entries[n] for n in (Path(j.path).name for j in jobs) if n in result.entries]
    # a failed program's fuel- and sorties-to-spec are unknown: listed, not in the tests
    summary = summarize([e for e in entries if e["failure"] is None])
    figs = write_burn_down(entries, out_dir / "figures")
    lines = [*report_text(entries, summary), "", f"wall time {wall:.0f} s"]
    data = {"mode": "program", **summary, "programs": entries, "wall_s": wall,
            "failures": result.failures, "figures": [str(p) for p in figs]}  # fmt: skip
    write_reports(out_dir, data, lines)
    if json_out:
        _print_json(data)
    else:
        for line in lines:
            out.print(line, markup=False, highlight=False)
        out.print(f"{len(entries)} programs; figures in {out_dir / 'figures'}", markup=False)
    if result.failures:
        raise typer.Exit(1)
