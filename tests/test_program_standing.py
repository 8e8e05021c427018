"""Where a program stands, as the cockpit shows it (program/standing.py): the open points from
a spec result worked out by hand, the line from a real program folder's files, and the
cockpit's program line (absent for a sortie of its own)."""

from __future__ import annotations

from pathlib import Path

import pytest
from tui_support import drive, lines, new_sortie

from ftplan.evaluation.spec import (
    CmLevel,
    DerivativeBands,
    MachPoint,
    Spec,
    SpecResult,
    open_points,
)
from ftplan.program.folder import Program
from ftplan.program.standing import grouped, program_standing
from ftplan.sortie.folder import Sortie
from ftplan.tui.app import CockpitApp


def _point(mach: float, cm: float | None, alpha: float, de: float, qhat: float) -> MachPoint:
    d2 = {"cm_alpha": alpha, "cm_de": de, "cm_qhat": qhat}
    return MachPoint(mach, 10, cm, d2, met=False)


def test_open_points_name_what_exceeds_its_band() -> None:
    spec = Spec(CmLevel(level=0.035), DerivativeBands(cm_alpha=0.10, cm_de=0.10, cm_qhat=None))
    result = SpecResult(
        met=False, cm_2sigma=0.04, cm_level=0.035, statistic="p90", derivatives_met=False,
        machs=(
            _point(0.5, 0.020, 0.05, 0.05, 9.0),   # all within (Cm_q^ not part of the spec)
            _point(0.9, 0.050, 0.05, 0.11, 1.0),   # Cm 2-sigma and Cm_de out
            _point(1.0, None, 0.12, 0.10, 1.0),    # nothing reachable; Cm_alpha out, Cm_de at
        ),
    )  # fmt: skip
    assert open_points(spec, result) == ["M0.9 Cm 2σ", "M0.9 cm_de", "M1.0 cm_alpha"]


@pytest.fixture()
def program_sortie(tmp_path: Path) -> Sortie:
    prog = Program.create(tmp_path / "prog", policy="greedy", cards=2, max_sorties=4)
    return prog.next_sortie()


def test_standing_before_the_first_plan(program_sortie: Sortie) -> None:
    st = program_standing(program_sortie)
    assert st is not None
    assert (st.program, st.number, st.max_sorties) == ("prog", 1, 4)
    assert st.fuel_before_lb == 0.0 and st.fuel_now_lb == 0.0 and st.cm_2sigma is None
    assert st.line() == (
        "program prog · sortie 1 of ≤ 4 · 0 lb (0 this sortie) · "
        "spec not checked yet (before the first plan)"
    )


def test_standing_reads_the_newest_spec_check(program_sortie: Sortie) -> None:
    program_sortie.log("spec_check", index=4, n_train=90, cm_2sigma=0.05, met=False,
                       derivatives_met=False, open=["M0.5 cm_qhat"])  # fmt: skip
    program_sortie.log("spec_check", index=5, n_train=140, cm_2sigma=0.031, met=False,
                       derivatives_met=False, open=["M1.0 cm_alpha", "M1.0 cm_qhat"])  # fmt: skip
    st = program_standing(program_sortie)
    assert st is not None
    assert st.line().endswith("spec open: Cm 2σ p90 0.031 ≤ 0.035 · open M1.0 Cm_α Cm_q̂")
    program_sortie.log("spec_check", index=6, n_train=190, cm_2sigma=0.030, met=True,
                       derivatives_met=True, open=[])  # fmt: skip
    assert program_standing(program_sortie).line().endswith("spec met: Cm 2σ p90 0.030 ≤ 0.035")


def test_open_points_grouped_by_mach() -> None:
    pts = ("M0.9 Cm 2σ", "M1.0 cm_alpha", "M1.0 cm_qhat")
    assert grouped(pts) == "M0.9 Cm 2σ, M1.0 Cm_α Cm_q̂"


def test_a_sortie_of_its_own_has_no_standing(tmp_path: Path, settings) -> None:
    assert program_standing(Sortie.load(new_sortie(tmp_path, settings))) is None


def _program_line(app: CockpitApp):
    async def script(pilot) -> list[str]:
        await pilot.pause()
        w = app.main.query_one("#program")
        return lines(w) if w.display else []

    return drive(app, script, size=(80, 24))


def test_cockpit_shows_the_program_line(program_sortie: Sortie) -> None:
    shown = _program_line(CockpitApp(program_sortie.path, live=False))
    assert " ".join(shown) == program_standing(program_sortie).line()  # wrapped, not cut


def test_cockpit_has_no_program_line_for_a_sortie_of_its_own(tmp_path: Path, settings) -> None:
    assert _program_line(CockpitApp(new_sortie(tmp_path, settings), live=False)) == []
