"""A maneuver's debrief: how it was flown (the cockpit's debrief screen before update, the CLI's
`update` after it) and what it did to the belief (the CLI's `update`, the cockpit's planning
step)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ftplan.presentation.rows import MISSING, Row, number, one_line, with_unit

if TYPE_CHECKING:
    from ftplan.belief.calibration import GridCalibration, HeldOutCheck
    from ftplan.sortie.debrief import Debrief
    from ftplan.telemetry.recorder import GapSummary

# the update-and-plan screen's one line after update
UPDATE_LINE = ("ΔU", "Nz RMS error", "true RMSE", "2σ coverage", "held-out RMSE")


def gaps_text(n: int, gaps: GapSummary | None = None) -> str:
    if not n:
        return "none"
    if gaps is None or not gaps.gaps:
        return str(n)
    return f"{n}: ~{gaps.missing_samples} samples missing, longest {gaps.longest_gap_s:.2f} s"


def flight_rows(d: Debrief, gaps: GapSummary | None = None) -> list[Row]:
    """Commanded vs flown: the flying half of the debrief (Debrief from debrief.flight_quality
    or debrief.yaml); `gaps` the recorder's gap summary, when at hand, details the gaps."""
    m = d.maneuver
    since = with_unit(d.fuel_since_previous_lb, ",.1f", "lb")
    return [
        Row("recorded", f"{d.samples} frames, {d.duration_s:.1f} s"),
        Row("Nz RMS error", with_unit(d.nz_rms_error_g, ".3f", "g")),
        Row("Nz max error", with_unit(d.nz_max_error_g, ".3f", "g")),
        Row("pilot start", with_unit(d.align_lag_s, "+.2f", "s")),
        Row("Nz peak / min", f"{d.nz_peak_g:+.2f} / {d.nz_min_g:+.2f} g"),
        Row("  card", f"{m.g_peak:+.2f} / {m.g_min:+.2f} g", style="dim"),
        Row("Mach", f"{number(d.mach_mean, '.3f')} (card {d.mach_target:.2f})"),
        Row("Mach dev max", number(d.mach_max_dev, ".3f")),
        Row("fuel burned", with_unit(d.fuel_burned_lb, ",.1f", "lb")),
        Row("  since prev.", since if since == MISSING else f"{since} (with the transition)"),
        Row("gaps", gaps_text(d.gaps, gaps), style="warn" if d.gaps else ""),
    ]


def calibration_rows(cal: GridCalibration | None, heldout: HeldOutCheck | None) -> list[Row]:
    """The belief against the stand-in's truth on the grid, and its held-out check."""
    rows = []
    if cal is not None:
        by_mach = " ".join(f"M{k}: {v:.4f}" for k, v in cal.rmse_by_mach.items())
        rows += [
            Row("2σ coverage", number(cal.coverage_2sigma, ".2f")),
            Row("mean |z|", number(cal.mean_abs_z, ".2f")),
            Row("NLPD", number(cal.nlpd, ".2f")),
            Row("RMSE by Mach", by_mach or MISSING),
        ]
    if heldout is not None:
        rows += [
            Row("held-out RMSE", number(heldout.rmse, ".4f")),
            Row(
                "held-out 2σ",
                f"{number(heldout.coverage_2sigma, '.2f')} ({heldout.n} samples)",
            ),
        ]
    return rows


def belief_rows(d: Debrief) -> list[Row]:
    """What the update did to the belief (ΔU once the GP exists, the truth on the stand-in),
    then what ingest left out or accepted as partial."""
    rows = []
    if d.dU is not None:
        rows += [
            Row("ΔU", number(d.dU, ".4f")),
            Row("cumulative ΔU", number(d.cum_dU, ".4f")),
            Row("U", number(d.U, ".4e")),
            Row("true RMSE", number(d.true_rmse, ".4f")),
        ]
    rows += calibration_rows(d.calibration, d.heldout)
    if d.dropped_rows:
        why = ", ".join(f"{k} {v}" for k, v in d.dropped_rows.items())
        rows.append(Row("rows dropped", why, style="warn"))
    rows += [Row("accepted partial", p, style="warn") for p in d.accepted_partial]
    if d.predicted_infeasible:  # the fixed card flew what its plan said the aircraft cannot
        rows.append(Row("predicted infeasible", d.predicted_infeasible, style="warn"))
    return rows


def update_line(d: Debrief) -> str:
    return one_line([*belief_rows(d), *flight_rows(d)], UPDATE_LINE) or "debrief written"
