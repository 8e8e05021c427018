"""Where a program stands: per sortie its cards, fuel and the spec at its end; the burn-down
(the spec's Cm statistic against cumulative fuel, before every planned card and at each
sortie's end); the test points per Mach (planned, flown, met); the derivative bands at each
sortie's end; on the stand-in the truth beside them (true RMSE, 2-sigma coverage)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from ftplan.core.fileio import read_mapping
from ftplan.evaluation.spec import SpecResult, evaluate_spec
from ftplan.evaluation.stability import sortie_derivatives
from ftplan.program.folder import Program, fuel_burned_lb
from ftplan.sortie.data import last_fuel_and_mach
from ftplan.sortie.folder import Phase, Sortie

if TYPE_CHECKING:
    from ftplan.sortie.store import ModelState


def spec_of_sortie(program: Program, sortie: Sortie, state: ModelState | None = None) -> SpecResult:
    """The program's spec on the sortie's current model."""
    state = sortie.model.load() if state is None else state
    return evaluate_spec(
        program.spec, state.belief, state.grid, state.weights, state.models, sortie.settings
    )


def _truth_after(sortie: Sortie, index: int | None) -> tuple[float | None, float | None]:
    """(true RMSE, 2-sigma coverage) of the belief after card `index` was ingested (None: after
    fit-baseline); (None, None) off the stand-in."""
    cal = None
    if index is not None:
        d = [x for x in sortie.debriefs() if x.index <= index and x.calibration is not None]
        if d:
            cal = dataclasses.asdict(d[-1].calibration)
    if cal is None and sortie.model.fitted:
        cal = sortie.model.fit_record().get("calibration")
    if not isinstance(cal, dict):
        return None, None
    return cal.get("true_rmse"), cal.get("coverage_2sigma")


def _card_lines(sortie: Sortie) -> list[dict[str, Any]]:
    out = []
    for s in sortie.slots():
        if not s.card_path.exists():
            continue
        m = sortie.read_card(s).maneuver
        state = "updated" if s.updated else ("recorded" if s.recorded else "to fly")
        out.append({"index": s.index, "kind": s.kind, "mach": m.mach, "card": m.label(),
                    "state": state})  # fmt: skip
    return out


def sortie_progress(program: Program, sortie: Sortie, fuel_before_lb: float) -> dict[str, Any]:
    """One sortie's row: cards, fuel, the spec at its end (or now) and the burn-down points."""
    burned = fuel_burned_lb(sortie)
    start = sortie.settings.flight.initial_fuel_lb
    points = []
    checks: dict[int, dict[str, Any]] = {}
    for e in sortie.events():
        if e.get("event") == "spec_check":
            checks[int(e["index"])] = e  # a plan run again: its last check
    for index, e in sorted(checks.items()):
        before = last_fuel_and_mach(sortie, before=index)
        fuel = 0.0 if before is None else start - before[0]
        rmse, cov = _truth_after(sortie, index - 1 if index > 1 else None)
        points.append({"sortie": sortie.name, "before_card": index, "n_train": e["n_train"],
                       "cum_fuel_lb": fuel_before_lb + fuel, "cm_2sigma": e["cm_2sigma"],
                       "met": e["met"], "true_rmse": rmse, "coverage_2sigma": cov})  # fmt: skip
    row: dict[str, Any] = {
        "sortie": sortie.name,
        "folder": str(sortie.path),
        "policy": sortie.policy,
        "phase": sortie.phase.value,
        "next_command": sortie.next_command(),
        "baseline": sortie.n_baseline > 0,
        "cards": _card_lines(sortie),
        "fuel_lb": burned,
        "cum_fuel_lb": fuel_before_lb + burned,
        "end": read_mapping(sortie.end_path) if sortie.end_path.exists() else None,
        "spec": None,
        "derivatives": None,
    }
    if sortie.model.fitted:
        state = sortie.model.load()
        spec = spec_of_sortie(program, sortie, state)
        rmse, cov = _truth_after(sortie, len(sortie.slots()))
        row.update(spec=spec.to_dict(), n_train=state.belief.n, true_rmse=rmse,
                   coverage_2sigma=cov)  # fmt: skip
        row["derivatives"] = sortie_derivatives(sortie)
        if sortie.phase is Phase.DONE:  # the sortie's end on the burn-down
            points.append({"sortie": sortie.name, "before_card": None, "n_train": state.belief.n,
                           "cum_fuel_lb": row["cum_fuel_lb"], "cm_2sigma": spec.cm_2sigma,
                           "met": spec.met, "true_rmse": rmse, "coverage_2sigma": cov})  # fmt: skip
    row["burn_down"] = points
    return row


def test_points(program: Program, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per Mach of the grid: cards planned and flown there across the program, and whether
    the newest model meets the spec there."""
    machs = program.settings.evaluation_grid.mach.values()
    latest = next((r["spec"] for r in reversed(rows) if r["spec"] is not None), None)
    met = {} if latest is None else {round(m["mach"], 3): m for m in latest["machs"]}
    out = []
    for mach in machs:
        cards = [c for r in rows for c in r["cards"] if abs(c["mach"] - mach) < 0.05]
        at = met.get(round(mach, 3))
        out.append({
            "mach": mach,
            "planned": sum(1 for c in cards if c["kind"] == "planned"),
            "flown": sum(1 for c in cards if c["state"] == "updated"),
            "met": None if at is None else bool(at["met"]),
            "cm_2sigma": None if at is None else at["cm_2sigma"],
            "derivatives_2sigma": None if at is None else at["derivatives_2sigma"],
        })  # fmt: skip
    return out


def program_status(program: Program) -> dict[str, Any]:
    """Everything `ftplan program status|report` shows, JSON-ready."""
    rows = []
    cum = 0.0
    for sortie in program.sorties():
        rows.append(sortie_progress(program, sortie, cum))
        cum = rows[-1]["cum_fuel_lb"]
    latest = next((r["spec"] for r in reversed(rows) if r["spec"] is not None), None)
    current = program.current()
    met = latest is not None and bool(latest["met"])
    if current is not None:
        next_cmd = current.next_command()
    elif met or len(rows) >= program.info.max_sorties:
        next_cmd = f"ftplan program report {program.path}"
    else:
        next_cmd = f"ftplan program next {program.path}"
    return {
        "program": str(program.path),
        **dataclasses.asdict(program.info),
        "spec": program.spec.to_dict(),
        "spec_met": met,
        "complete": met and current is None,
        "sorties_flown": sum(1 for r in rows if r["phase"] == "done"),
        "fuel_lb": cum,
        "next_command": next_cmd,
        "sorties": rows,
        "burn_down": [p for r in rows for p in r["burn_down"]],
        "test_points": test_points(program, rows),
    }
