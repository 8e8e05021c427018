"""The words and numbers the CLI and the cockpit both show: the card, why it was chosen, the
debrief and the fit.

The functions here produce the content (rows of label, value text, unit and a style hint, in
the order both front ends show them; one missing-value marker, MISSING); cli/ prints it on the
console and tui/ puts it in its panels, both through presentation.table.
"""

from ftplan.presentation.card import card_phase, card_rows
from ftplan.presentation.debrief import belief_rows, calibration_rows, flight_rows, update_line
from ftplan.presentation.fit import fit_line, fit_rows
from ftplan.presentation.rows import MISSING, Row, number, one_line, with_unit
from ftplan.presentation.why import Why, card_why, why_line, why_of

__all__ = [
    "MISSING",
    "Row",
    "Why",
    "belief_rows",
    "calibration_rows",
    "card_phase",
    "card_rows",
    "card_why",
    "fit_line",
    "fit_rows",
    "flight_rows",
    "number",
    "one_line",
    "update_line",
    "why_line",
    "why_of",
    "with_unit",
]
