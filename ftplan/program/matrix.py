"""The fixed test-point matrix: the fixed card (paper Table I) widened to every Mach of the
evaluation grid. Table I's distinct shapes (gdot up/down, g peak, g min, in their first order)
are each flown at every grid Mach, ascending: the 2 g shape across the envelope first, then 3 g,
then 4 g, the build-up Table I itself follows (its 2 g cards before its 3 g and 4 g ones). The
matrix is flown in order across a program's sorties, from the top again when it runs out."""

from __future__ import annotations

import math

from ftplan.maneuvers.card import Maneuver
from ftplan.settings import Settings


def test_point_matrix(settings: Settings) -> tuple[Maneuver, ...]:
    shapes: list[tuple[float, float, float, float]] = []
    for m in settings.fixed_card:
        shape = (m.gdot_up, m.gdot_down, m.g_peak, m.g_min)
        if shape not in shapes:
            shapes.append(shape)
    machs = settings.evaluation_grid.mach.values()
    return tuple(
        Maneuver(mach=float(round(mach, 3)), gdot_up=up, gdot_down=down, g_peak=peak, g_min=low)
        for up, down, peak, low in shapes
        for mach in machs
    )


def fixed_card_for(settings: Settings, offset: int, n_cards: int) -> tuple[Maneuver, ...]:
    """A sortie's fixed_card: the matrix from entry `offset` on (the cards the program's earlier
    sorties flew), a whole number of matrix lengths long and at least n_cards (a budgeted sortie's
    fixed planner cycles over it)."""
    matrix = test_point_matrix(settings)
    size = len(matrix) * max(1, math.ceil(n_cards / len(matrix)))
    return tuple(matrix[(offset + i) % len(matrix)] for i in range(size))
