"""What fit-baseline produced: the CLI's `fit-baseline` and the cockpit's planning step."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ftplan.presentation.debrief import calibration_rows
from ftplan.presentation.rows import Row, number, one_line

if TYPE_CHECKING:
    from ftplan.sortie.fitrecord import FitSummary

FIT_LINE = ("U_0", "true RMSE", "2σ coverage")


def fit_rows(f: FitSummary) -> list[Row]:
    return [
        Row("training", f"{f.n_train} points, fitted in {f.fit_seconds:.1f} s"),
        Row("U_0", number(f.U0, ".4g")),
        Row("true RMSE", number(f.true_rmse, ".4f")),
        *calibration_rows(f.calibration, None),
        Row("Cm from", ", ".join(sorted(set(f.cm_methods)))),
        Row("length scales", " ".join(f"{v:.3g}" for v in f.length_scales)),
        Row("signal var", number(f.signal_variance, ".3g")),
        Row("noise var", number(f.noise_variance, ".3g")),
        *([] if f.broad_ratio is None else [Row("broad part", f"{f.broad_ratio:.3g} x s2")]),
        Row("profile", f.profile),
        *([] if f.trend_gate_refused is None else [
            Row("trend", f"least squares refused by gp.trend_gate: {f.trend_gate_refused}")]),
    ]  # fmt: skip


def fit_line(f: FitSummary) -> str:
    return one_line(fit_rows(f), FIT_LINE) or "fitted"
