"""The fit record: what fit-baseline produced, as the model store keeps it (model/fit.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from ftplan.belief.calibration import GridCalibration


@dataclass(frozen=True)
class FitSummary:
    """What fit-baseline produced (also what the model store keeps as the fit record)."""

    n_train: int
    U0: float
    true_rmse: float | None
    true_rmse_all: float | None  # uniform over the whole grid (= true_rmse with uniform weights)
    length_scales: tuple[float, ...]
    signal_variance: float
    noise_variance: float
    log_marginal_likelihood: float
    cm_methods: tuple[str, ...]
    fit_seconds: float
    profile: str = "paper"
    calibration: GridCalibration | None = None  # stand-in only
    # gp.trend_gate refused the least-squares trend (why); absent from fit.yaml when None
    trend_gate_refused: str | None = None
    # gp.broad: the kernel's fitted broad part kappa (belief/broad.py); absent when None
    broad_ratio: float | None = None
