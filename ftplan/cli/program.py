"""`ftplan program new|next|fly|status|report`: the test program, sorties flown one after
another until the model meets its spec (ftplan/program/)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ftplan.cli.base import JsonFlag, _friendly, _one_line_text, _print_json, app, out

program_app = typer.Typer(
    help="The test program: sorties flown until the model meets its spec.",
    no_args_is_help=True,
    rich_markup_mode="markdown",
)
app.add_typer(program_app, name="program")

ProgDir = Annotated[Path, typer.Argument(help="The program folder.", show_default=False)]
FiguresOpt = Annotated[
    Path | None, typer.Option("--figures", help="Write the burn-down and band PNGs here.")
]


@program_app.command("new")
@_friendly
def program_new(
    prog: ProgDir,
    policy: Annotated[str, typer.Option(help="mcts, lookahead, greedy or fixed (the matrix).")] = (
        "greedy"
    ),
    profile: Annotated[str, typer.Option(help="Settings profile: ftplan or paper.")] = "ftplan",
    aircraft: Annotated[
        str | None, typer.Option(help="configs/aircraft/<name>.yaml (default: the config's).")
    ] = None,
    spec: Annotated[
        Path | None, typer.Option(help="Spec file (default: configs/spec/default.yaml).")
    ] = None,
    sortie_fuel: Annotated[
        float | None, typer.Option(help="Fuel budget per sortie, lb (default: count-limited).")
    ] = None,
    cards: Annotated[int | None, typer.Option(help="Planned cards per sortie at most.")] = None,
    max_sorties: Annotated[int, typer.Option(help="The program's sortie limit.")] = 10,
    seed: Annotated[int, typer.Option(help="Planner and stand-in seed.")] = 0,
    source: Annotated[str, typer.Option(help="sim (the stand-in) or xplane.")] = "sim",
    config: Annotated[Path | None, typer.Option(help="Settings file.")] = None,
    json_out: JsonFlag = False,
) -> None:
    """Create a program folder (program.yaml, the settings and spec snapshots)."""
    from ftplan.program.folder import Program

    p = Program.create(
        prog, policy=policy, profile=profile, aircraft=aircraft, spec_file=spec,
        sortie_fuel_lb=sortie_fuel, cards=cards, max_sorties=max_sorties, seed=seed,
        source=source, config=config,
    )  # fmt: skip
    nxt = f"ftplan program {'fly' if source == 'sim' else 'next'} {p.path}"
    if json_out:
        _print_json({"program": str(p.path), "policy": policy, "next_command": nxt})
        return
    out.print(
        f"created program [b]{p.path}[/] (policy {policy}, profile {profile}, spec "
        f"{p.spec.name}, {p.info.cards} cards per sortie, at most {max_sorties} sorties)"
    )
    out.print(f"next: [b]{nxt}[/]")


@program_app.command("next")
@_friendly
def program_next(
    prog: ProgDir,
    baseline: Annotated[bool, typer.Option(help="Fly the baseline cards again.")] = False,
    json_out: JsonFlag = False,
) -> None:
    """Create the next sortie; its belief starts from every sample flown so far."""
    from ftplan.program.folder import Program

    sortie = Program.load(prog).next_sortie(baseline=baseline)
    if json_out:
        _print_json({"sortie": str(sortie.path), "next_command": sortie.next_command()})
        return
    out.print(
        f"created sortie [b]{sortie.path}[/] ({len(sortie.info.prior)} earlier sorties' data)"
    )
    out.print(f"next: [b]{sortie.next_command()}[/]")


@program_app.command("fly")
@_friendly
def program_fly(
    prog: ProgDir,
    source: Annotated[str, typer.Option(help="sim: the stand-in, headless.")] = "sim",
    all_sorties: Annotated[
        bool, typer.Option("--all", help="Fly sorties until the spec or the limit.")
    ] = False,
    json_out: JsonFlag = False,
) -> None:
    """Fly the next whole sortie on the stand-in (or the unfinished one, where it stopped)."""
    from ftplan.core.errors import SortieError
    from ftplan.program.fly import fly_next, fly_program
    from ftplan.program.folder import Program

    if source != "sim":
        raise SortieError(f"--source: {source!r}: only sim (the stand-in) flies headless")
    p = Program.load(prog)
    flown: list[str] = []
    if all_sorties:
        fly_program(p, on_sortie=lambda s: flown.append(str(s.path)))
    else:
        flown.append(str(fly_next(p).path))
    _show(p, json_out, flown)


@program_app.command("status")
@_friendly
def program_status_cmd(prog: ProgDir, json_out: JsonFlag = False) -> None:
    """The burn-down, the sorties and the test points per Mach."""
    from ftplan.program.folder import Program

    _show(Program.load(prog), json_out)


@program_app.command("report")
@_friendly
def program_report(prog: ProgDir, json_out: JsonFlag = False, figures: FiguresOpt = None) -> None:
    """status, with the derivative bands per sortie and (--figures) the PNGs."""
    from ftplan.program.folder import Program

    _show(Program.load(prog), json_out, figures=figures, bands=True)


def _show(
    p: Any, json_out: bool, flown: list[str] | None = None, figures: Path | None = None,
    bands: bool = False,
) -> None:  # fmt: skip
    from ftplan.program.progress import program_status

    st = program_status(p)
    written = []
    if figures is not None:
        from ftplan.program.figures import write_figures

        written = [str(f) for f in write_figures(st, figures)]
    if json_out:
        _print_json({**st, "flown": flown or [], "figures": written})
        return
    from ftplan.program.render import render_status

    for line in render_status(st, bands):
        out.print(line)
    for f in written:
        out.print(f"wrote {_one_line_text(f)}")
