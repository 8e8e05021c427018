"""Recorded flight-test data: `ftplan import`, and the checks behind `report --validate` and
`report --short-period`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ftplan.cli.base import JsonFlag, SortieDir, _friendly, _print_json, app, err, out
from ftplan.core.errors import SortieError

# --------------------------------------------------------------------------- import / validate


@app.command("import")
@_friendly
def import_(
    csv_file: Annotated[
        Path, typer.Argument(help="Flight-test time history (CSV).", show_default=False)
    ],
    sortie_dir: SortieDir,
    map_file: Annotated[
        Path,
        typer.Option("--map", help="Import map (configs/import/*.yaml, e.g. t38-tps.yaml)."),
    ],
    events: Annotated[
        str | None,
        typer.Option(help="Comma-separated event tags (default: every tagged rollercoaster)."),
    ] = None,
    policy: Annotated[str, typer.Option(help="Planner for `ftplan plan`.")] = "mcts",
    seed: Annotated[int, typer.Option(help="Planner seed.")] = 0,
    config: Annotated[
        Path | None, typer.Option(help="Base settings (default: configs/ftplan.yaml).")
    ] = None,
    profile: Annotated[
        str,
        typer.Option(
            help="Settings profile from configs/profiles/ under the map's settings (ftplan: the "
            "one validated in docs/t38-validation.md; paper: the base file and the map alone)."
        ),
    ] = "ftplan",
    json_out: JsonFlag = False,
) -> None:
    """Import recorded flight-test events into a new sortie folder, one maneuver per event.

    The sortie is marked `source: import`: `fit-baseline`, `plan` and `report --validate` work
    on it, `fly` refuses it.
    """
    from ftplan.importer import import_flight_test

    wanted = None if events is None else [e.strip() for e in events.split(",") if e.strip()]
    if wanted is not None and not wanted:
        raise SortieError("--events: give at least one event tag, e.g. --events 2,7")
    summary = import_flight_test(
        csv_file, sortie_dir, map_file, wanted, policy=policy, seed=seed, config=config,
        profile=profile,
    )  # fmt: skip
    if json_out:
        _print_json(summary)
        return
    out.print(f"imported [b]{summary.sortie}[/] ({summary.aircraft}) from {csv_file}")
    for m in summary.maneuvers:
        out.print(
            f"  {m.index:02d}  event {m.event:>4}  {m.rows:4d} rows (lines {m.lines}), "
            f"{m.duration_s:5.1f} s  {m.maneuver.label()}",
            markup=False,
        )
    out.print(f"next: [b]ftplan fit-baseline {summary.sortie}[/]")


def _report_validation(
    sortie_dirs: list[Path], figures: Path | None, json_out: bool
) -> dict[str, Any] | None:
    """Print the table, or with json_out return the payload (the caller prints the JSON)."""
    from rich.table import Table

    from ftplan.evaluation.validation import leave_one_event_out, write_figures
    from ftplan.sortie.folder import Sortie

    if len(sortie_dirs) != 1:
        raise SortieError("--validate: give one sortie folder")
    sortie = Sortie.load(sortie_dirs[0])
    with err.status("leave-one-event-out: fitting the GP once per held-out maneuver ..."):
        v = leave_one_event_out(sortie)
    paths = write_figures(v, figures if figures is not None else sortie.path / "validation")
    if json_out:
        return {**v.summary(), "figures": [str(p) for p in paths]}
    t = Table(title=f"{sortie.name}: leave-one-event-out Cm prediction (GP vs baselines)")
    for col in ("event", "n", "RMSE GP", "RMSE lin", "RMSE trim lin", "RMSE Cm=0", "2σ cov GP",
                "2σ cov lin", "2σ cov trim lin", "NLPD GP", "NLPD lin"):  # fmt: skip
        t.add_column(col, justify="right")
    for e in v.events:
        tl, z = e.trim_linear, e.zero
        t.add_row(e.label, str(e.n), f"{e.gp.rmse:.2e}", f"{e.linear.rmse:.2e}",
                  f"{tl.rmse:.2e}" if tl else "-", f"{z.rmse:.2e}" if z else "-",
                  f"{e.gp.coverage_2sigma:.2f}", f"{e.linear.coverage_2sigma:.2f}",
                  f"{tl.coverage_2sigma:.2f}" if tl else "-",
                  f"{e.gp.nlpd:.2f}", f"{e.linear.nlpd:.2f}")  # fmt: skip
    out.print(t)
    sm = v.summary()
    out.print(
        f"GP RMSE below linear on {sm['gp_better_rmse']}/{len(v.events)} events, below Cm = 0 "
        f"on {sm['gp_better_rmse_than_zero']}, <= trim-feature linear on "
        f"{sm['gp_not_worse_rmse_than_trim_linear']}; lowest GP 2σ coverage "
        f"{sm['gp_min_coverage_2sigma']:.3f}",
        markup=False,
    )
    for p in paths:
        out.print(f"figure: {p}", markup=False)
    return None


def _report_short_period(
    sortie_dirs: list[Path], figures: Path | None, json_out: bool
) -> dict[str, Any] | None:
    """Print the table, or with json_out return the payload (the caller prints the JSON)."""
    from rich.table import Table

    from ftplan.evaluation.shortperiod import check_against_history, require_model, write_figure
    from ftplan.presentation import number
    from ftplan.sortie.folder import Sortie

    if len(sortie_dirs) != 1:
        raise SortieError("--short-period: give one sortie folder")
    sortie = Sortie.load(sortie_dirs[0])
    require_model(sortie)
    with err.status("short period: fitting a C_Z GP and differentiating both models ..."):
        chk = check_against_history(sortie)
    path = write_figure(chk, figures if figures is not None else sortie.path / "validation")
    if json_out:
        return {**chk.summary(), "figure": str(path)}
    t = Table(title=f"{sortie.name}: short period at the historical T-38 conditions (1 g trim)")
    for col in ("Mach", "q̄ psf", "ω hist Hz", "ω GP", "ω lin", "ζ hist", "ζ GP", "ζ lin"):
        t.add_column(col, justify="right")
    for r in chk.rows:
        t.add_row(f"{r['mach']:.2f}", f"{r['qbar_psf']:.0f}", f"{r['omega_hz_history']:.2f}",
                  number(r["omega_hz_gp"], ".2f"), number(r["omega_hz_linear"], ".2f"),
                  f"{r['zeta_history']:.2f}", number(r["zeta_gp"], ".2f"),
                  number(r["zeta_linear"], ".2f"))  # fmt: skip
    out.print(t)
    e = chk.rmse
    out.print(
        f"RMSE vs history: ω_sp GP {e['omega_hz_gp']:.3f} Hz, linear {e['omega_hz_linear']:.3f} "
        f"Hz; ζ_sp GP {e['zeta_gp']:.3f}, linear {e['zeta_linear']:.3f}",
        markup=False,
    )
    out.print(f"figure: {path}", markup=False)
    return None
