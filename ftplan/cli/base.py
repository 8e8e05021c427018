"""The `ftplan` Typer app, its one-line error handling and the console output the commands
share."""

from __future__ import annotations

import functools
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
import typer.core

try:  # typer >= 0.2x raises its vendored click's exceptions, not the click package's
    from typer import _click as click
    from typer.exceptions import Abort  # not in the vendored click.exceptions
except ImportError:  # pragma: no cover - older typer on plain click
    import click  # type: ignore[no-redef]
    from click.exceptions import Abort  # type: ignore[no-redef,assignment]
from rich.console import Console

from ftplan.core.errors import FtplanError


def _no_flag_metavars(command: Any) -> None:
    """Typer's rich help lists a type for every option, `<bool>` for a flag too (its plain help
    does not); a flag takes no value, so its type column stays empty."""
    help_option = command.get_help_option(click.Context(command))  # made once, then cached
    for param in [*command.params, help_option]:
        if isinstance(param, typer.core.TyperOption) and (param.is_flag or param.count):
            param.display_type_rich = lambda ctx: None  # type: ignore[method-assign]
    for sub in getattr(command, "commands", {}).values():
        _no_flag_metavars(sub)


class _OneLineUsageErrors(typer.core.TyperGroup):
    """Typer's own usage errors (unknown option, --port 70000, missing DIR) as the one stderr
    line every other error is, not a 5-line box."""

    def main(self, *args: Any, standalone_mode: bool = True, **kwargs: Any) -> Any:
        _no_flag_metavars(self)
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)
        except click.exceptions.NoArgsIsHelpError as e:  # bare `ftplan`: the help, as before
            e.show()
            sys.exit(e.exit_code)
        except click.ClickException as e:
            ctx = getattr(e, "ctx", None)
            see = f" (see `{ctx.command_path} --help`)" if ctx is not None else ""
            typer.echo(f"ftplan: error: {_one_line_text(e.format_message())}{see}", err=True)
            sys.exit(e.exit_code)
        except Abort:
            typer.echo("ftplan: aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


app = typer.Typer(
    cls=_OneLineUsageErrors,
    name="ftplan",
    help=(
        "Which flight-test maneuver to fly next: a GP model of Cm, wIVR acquisition and "
        "MCTS / greedy / fixed planners, flown on X-Plane over UDP or on a JSBSim F-16 stand-in."
        "\n\nA sortie: `ftplan new DIR`, then `ftplan fly DIR` + `ftplan update DIR` for the three "
        "baseline cards, `ftplan fit-baseline DIR`, then `ftplan plan DIR`, `fly`, `update` for "
        "each planned card, and `ftplan report DIR`. `ftplan status DIR` tells what is next."
    ),
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    # markdown: docstring paragraphs reflow to the terminal instead of keeping source line breaks
    rich_markup_mode="markdown",
)


def _print_version(value: bool) -> None:
    if value:
        from ftplan import __version__

        typer.echo(f"ftplan {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    pass


# A terminal gets its own width. A pipe or a file gets a page wider than any table, so every
# table is drawn at its natural width and no line is wrapped: nothing is cut to "…" (issue 25).
PIPE_WIDTH = 1000
out = Console(highlight=False, width=None if sys.stdout.isatty() else PIPE_WIDTH)
err = Console(stderr=True, highlight=False)

F = TypeVar("F", bound=Callable[..., Any])

SortieDir = Annotated[Path, typer.Argument(help="The sortie folder.", show_default=False)]
JsonFlag = Annotated[bool, typer.Option("--json", help="Print JSON instead of tables.")]
FuelBudgetOpt = Annotated[
    float | None,
    typer.Option(
        help="Fly planner cards until this much fuel (lb) is burned after the baseline, "
        "instead of a fixed count; a card is planned only if its predicted fuel fits.",
    ),
]
FuelReserveOpt = Annotated[
    float | None,
    typer.Option(min=0.0, help="Fuel (lb) kept back from --fuel-budget (default: the config's)."),
]


def _friendly(fn: F) -> F:
    """Map user-facing problems to one stderr line and a non-zero exit, never a traceback."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except FtplanError as e:
            typer.echo(f"ftplan: error: {_one_line(e)}", err=True)
            raise typer.Exit(e.exit_code) from None
        except OSError as e:
            where = f"{e.filename}: " if getattr(e, "filename", None) else ""
            typer.echo(
                f"ftplan: error: {where}{_one_line(e) if not e.strerror else e.strerror}", err=True
            )
            raise typer.Exit(2) from None
        except KeyboardInterrupt:
            typer.echo(
                "ftplan: interrupted (anything recorded is saved; `ftplan status DIR` tells "
                "what comes next)",
                err=True,
            )
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]


def _one_line(e: BaseException) -> str:
    return _one_line_text(str(e)) or e.__class__.__name__


def _one_line_text(text: str, limit: int = 2000) -> str:
    """Whitespace folded; a runaway message (a value quoted whole) cut to `limit` chars."""
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 1] + "…"


def _print_json(data: Any) -> None:
    from ftplan.core.fileio import plain

    sys.stdout.write(json.dumps(_finite(plain(data)), indent=1, allow_nan=False) + "\n")


def _finite(obj: Any) -> Any:
    """±inf (e.g. from a hand-edited debrief) to null: strict JSON has no infinities."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def print_rows(rows: Any, label_width: int = 10) -> None:
    """Rows of ftplan.presentation, laid out as the cockpit's panels show them."""
    from ftplan.presentation.table import rows_table

    out.print(rows_table(rows, label_width))


def print_card(sortie: Any, card: Any) -> None:
    """The card as the cockpit's card panel shows it: phase, numbers, then why."""
    from ftplan.presentation import card_why
    from ftplan.presentation.table import card_table, why_renderable

    out.print(card_table(card, sortie.settings.flight.reference_altitude_ft))
    why = card_why(sortie, card)
    if why is not None:
        out.print(why_renderable(why))
