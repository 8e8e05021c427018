"""Flying a program on the stand-in, headless, as a campaign flies a sortie (campaign/run.py's
fly_phases): `fly_next` flies the next whole sortie, or the unfinished one where it stopped
(an incomplete recording is flown again, everything recorded and updated is kept); `fly_program`
flies sorties until the spec is met or the program's sortie limit."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ftplan.campaign.run import fly_phases
from ftplan.core.durability import sync_deferred
from ftplan.core.errors import SortieError
from ftplan.core.threads import one_blas_thread
from ftplan.program.folder import Program, ProgramError
from ftplan.sortie.folder import Sortie
from ftplan.sortie.lock import sortie_lock

if TYPE_CHECKING:
    from ftplan.sim.simconfig import SimConfig

SortieDone = Callable[[Sortie], None]


def fly_next(program: Program, sim: SimConfig | None = None, deferred_sync: bool = False) -> Sortie:
    """Fly the program's unfinished sortie to its end, or create the next one and fly it."""
    if program.info.source != "sim":
        raise ProgramError(
            f"{program.path}: a program on {program.info.source} is flown card by card "
            "(`ftplan program next`, then the sortie's own commands)"
        )
    sortie = program.current()
    resumed = sortie is not None
    if sortie is None:
        sortie = program.next_sortie()
    if sortie.source != "sim":
        raise SortieError(f"{sortie.path}: source {sortie.source}, not the stand-in")
    with sortie_lock(sortie.path, "program fly"), one_blas_thread():
        if deferred_sync:  # campaigns: one os.sync() per sortie (core/durability.py)
            with sync_deferred():
                fly_phases(sortie, None, sim)
        else:
            fly_phases(sortie, None, sim)
    sortie.log("program_sortie_done", resumed=resumed)
    return sortie


def fly_program(
    program: Program,
    max_sorties: int | None = None,
    sim: SimConfig | None = None,
    on_sortie: SortieDone | None = None,
    deferred_sync: bool = False,
) -> Program:
    """Fly sorties until the spec is met or max_sorties (default: the program's limit)."""
    limit = (
        program.info.max_sorties
        if max_sorties is None
        else min(max_sorties, program.info.max_sorties)
    )
    while True:
        done = program.current() is None
        if done and (program.complete or len(program.sortie_paths()) >= limit):
            return program
        sortie = fly_next(program, sim, deferred_sync)
        if on_sortie is not None:
            on_sortie(sortie)
