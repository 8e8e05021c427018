"""Validation without truth: leave-one-event-out prediction of measured Cm time histories.

Real flight-test data have no true Cm to compare with, only Cm measured from the pitch
equation. So each recorded maneuver (an imported event) is held out in turn; the models are
fitted on the others and predict the held-out time history from its states:

* the GP: `GPBelief.fit` on the other maneuvers (hyperparameters refitted, nothing from the
  held-out event), predictive variance = latent variance + sigma_n^2;
* the classic equation-error baseline: ordinary least squares of Cm on [1, the 8 states],
  predictive variance s^2 (1 + x0^T (A^T A)^+ x0) with s^2 the residual variance;
* two more baselines (ftplan/baselines.py): least squares on the trim-referenced features,
  and Cm = 0.

The trims (each maneuver's first second of states, belief/trend.py) are inputs known before a
maneuver is flown, so the held-out event's own trim is used; its Cm never is. The GP is trained
on every gp.train_stride-th sample of the other events (as fit-baseline) and predicts all
samples of the held-out one.

Scores per held-out event: RMSE, the share of samples within 2 predictive sigma (coverage),
and NLPD = mean(log(2 pi sigma^2)/2 + (y - mu)^2 / (2 sigma^2)).
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ftplan.belief.gp import GPBelief
from ftplan.belief.trend import trim_table
from ftplan.core.errors import SortieError
from ftplan.core.fileio import atomic_write_bytes, read_mapping
from ftplan.core.threads import one_blas_thread
from ftplan.evaluation.baselines import TrimLinearModel, trim_basis, zero_model
from ftplan.settings import Settings
from ftplan.sortie.data import telemetry, training_data
from ftplan.sortie.folder import ManeuverSlot, Sortie


@dataclass(frozen=True)
class Scores:
    rmse: float
    coverage_2sigma: float
    nlpd: float


def scores(y: np.ndarray, mu: np.ndarray, var: np.ndarray) -> Scores:
    """RMSE, 2-sigma coverage and mean negative log predictive density (Gaussian)."""
    y, mu, var = (np.asarray(a, float) for a in (y, mu, var))
    err = y - mu
    return Scores(
        rmse=float(np.sqrt(np.mean(err * err))),
        coverage_2sigma=float(np.mean(np.abs(err) <= 2.0 * np.sqrt(var))),
        nlpd=float(np.mean(0.5 * np.log(2.0 * np.pi * var) + err * err / (2.0 * var))),
    )


@dataclass(frozen=True)
class LinearModel:
    """Cm = b0 + b . x by least squares over the 8 GP states (equation-error method)."""

    coef: np.ndarray  # (9,) intercept first, per physical unit of each state
    lower: np.ndarray  # column scaling used for conditioning
    span: np.ndarray
    gram_pinv: np.ndarray  # (A^T A)^+ in scaled columns
    residual_variance: float

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray) -> LinearModel:
        x, y = np.asarray(x, float), np.asarray(y, float)
        lower = x.min(axis=0)
        span = np.where(np.ptp(x, axis=0) > 0, np.ptp(x, axis=0), 1.0)
        a = np.column_stack([np.ones(len(y)), (x - lower) / span])
        beta, *_ = np.linalg.lstsq(a, y, rcond=None)
        resid = y - a @ beta
        dof = max(len(y) - np.linalg.matrix_rank(a), 1)
        coef = np.concatenate([[beta[0] - np.sum(beta[1:] * lower / span)], beta[1:] / span])
        return cls(coef, lower, span, np.linalg.pinv(a.T @ a), float(resid @ resid / dof))

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(mean, predictive variance) at states x (m, 8)."""
        x = np.atleast_2d(np.asarray(x, float))
        a = np.column_stack([np.ones(len(x)), (x - self.lower) / self.span])
        mu = self.coef[0] + x @ self.coef[1:]
        lev = np.einsum("ij,jk,ik->i", a, self.gram_pinv, a)
        return mu, self.residual_variance * (1.0 + lev)


@dataclass(frozen=True)
class EventValidation:
    index: int
    label: str  # the event tag (imported) or the maneuver folder
    n: int
    gp: Scores
    linear: Scores
    time_s: np.ndarray = field(repr=False)
    cm: np.ndarray = field(repr=False)
    gp_mean: np.ndarray = field(repr=False)
    gp_var: np.ndarray = field(repr=False)
    linear_mean: np.ndarray = field(repr=False)
    noise_variance: float = 0.0
    trim_linear: Scores | None = None
    zero: Scores | None = None
    trim_linear_mean: np.ndarray | None = field(default=None, repr=False)

    def row(self) -> dict[str, float | int | str]:
        return {
            "index": self.index, "event": self.label, "n": self.n,
            "gp_rmse": self.gp.rmse, "linear_rmse": self.linear.rmse,
            "gp_coverage_2sigma": self.gp.coverage_2sigma,
            "linear_coverage_2sigma": self.linear.coverage_2sigma,
            "gp_nlpd": self.gp.nlpd, "linear_nlpd": self.linear.nlpd,
            "gp_noise_variance": self.noise_variance,
            **_extra_scores("trim_linear", self.trim_linear), **_extra_scores("zero", self.zero),
        }  # fmt: skip


def _extra_scores(name: str, s: Scores | None) -> dict[str, float]:
    if s is None:
        return {}
    return {f"{name}_rmse": s.rmse, f"{name}_coverage_2sigma": s.coverage_2sigma,
            f"{name}_nlpd": s.nlpd}  # fmt: skip


@dataclass(frozen=True)
class Validation:
    sortie: str
    events: tuple[EventValidation, ...]

    def summary(self) -> dict[str, object]:
        rows = [e.row() for e in self.events]
        return {
            "sortie": self.sortie,
            "method": "leave-one-event-out",
            "events": rows,
            "gp_better_rmse": sum(1 for e in self.events if e.gp.rmse < e.linear.rmse),
            "gp_better_rmse_than_zero": sum(
                1 for e in self.events if e.zero is not None and e.gp.rmse < e.zero.rmse
            ),
            "gp_not_worse_rmse_than_trim_linear": sum(
                1 for e in self.events if e.trim_linear and e.gp.rmse <= e.trim_linear.rmse
            ),
            "gp_min_coverage_2sigma": min(e.gp.coverage_2sigma for e in self.events),
        }


def _event_label(slot: ManeuverSlot) -> str:
    rec = slot.recording_path
    if rec.exists():
        origin = read_mapping(rec).get("imported_from")
        if isinstance(origin, dict) and origin.get("event") is not None:
            return str(origin["event"])
    return str(slot.path.name)


def event_data(sortie: Sortie) -> list[tuple[int, str, np.ndarray, np.ndarray, np.ndarray]]:
    """(index, label, time, states, Cm) per recorded maneuver, through the fit's own path."""

    out = []
    for slot in sortie.slots():
        if not slot.recorded:
            continue
        tel = telemetry(slot)
        x, y, _ = training_data(tel, sortie.settings)
        if len(y) != len(tel):
            raise SortieError(
                f"{slot.telemetry_path}: {len(tel) - len(y)} row(s) without a complete state; "
                "validation needs whole time histories"
            )
        out.append((slot.index, _event_label(slot), tel["time_s"], x, y))
    return out


def leave_one_event_out(sortie: Sortie, settings: Settings | None = None) -> Validation:
    """Fit on all recorded maneuvers but one, predict that one; for every maneuver."""
    settings = settings or sortie.settings
    data = event_data(sortie)
    if len(data) < 2:
        raise SortieError(f"{sortie.path}: leave-one-event-out needs 2+ recorded maneuvers")
    results = []
    trims = trim_table([d[3] for d in data], [d[2] for d in data], settings)
    stride = settings.gp.train_stride
    for k, (index, label, t, x, y) in enumerate(data):
        xt = np.vstack([d[3][::stride] for j, d in enumerate(data) if j != k])
        yt = np.concatenate([d[4][::stride] for j, d in enumerate(data) if j != k])
        gp = GPBelief.fit(xt, yt, settings, trims=trims)
        with one_blas_thread():
            mu, var = gp.predict(x)
        var_y = var + gp.noise_at(x)
        # the baselines on every training sample (least squares wants them all)
        xa = np.vstack([d[3] for j, d in enumerate(data) if j != k])
        ya = np.concatenate([d[4] for j, d in enumerate(data) if j != k])
        lmu, lvar = LinearModel.fit(xa, ya).predict(x)
        tmu, tvar = TrimLinearModel.fit(trim_basis(settings, trims), xa, ya).predict(x)
        zmu, zvar = zero_model(ya, len(y))
        results.append(
            EventValidation(
                index,
                label,
                len(y),
                scores(y, mu, var_y),
                scores(y, lmu, lvar),
                t,
                y,
                mu,
                var_y,
                lmu,
                gp.noise_variance,
                scores(y, tmu, tvar),
                scores(y, zmu, zvar),
                tmu,
            )  # fmt: skip
        )
    return Validation(str(sortie.path), tuple(results))


def write_figures(v: Validation, out: Path) -> list[Path]:
    """One PNG per held-out event: measured Cm, GP mean +- 2 sigma, the linear model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for e in v.events:
        fig, ax = plt.subplots(figsize=(9, 3.6), dpi=110)
        t = e.time_s - e.time_s[0]
        sd = np.sqrt(e.gp_var)
        ax.fill_between(t, e.gp_mean - 2 * sd, e.gp_mean + 2 * sd, color="tab:blue", alpha=0.25,
                        lw=0, label="GP ±2σ (predictive)")  # fmt: skip
        ax.plot(t, e.cm, color="k", lw=1.0, label="measured Cm (pitch equation)")
        ax.plot(t, e.gp_mean, color="tab:blue", lw=1.2, label=f"GP mean, RMSE {e.gp.rmse:.2e}")
        ax.plot(t, e.linear_mean, color="tab:orange", lw=1.0, ls="--",
                label=f"linear LS, RMSE {e.linear.rmse:.2e}")  # fmt: skip
        ax.set_xlabel("time in event (s)")
        ax.set_ylabel("Cm")
        ax.set_title(
            f"event {e.label} held out (fitted on the other {len(v.events) - 1}): GP 2σ coverage "
            f"{e.gp.coverage_2sigma:.2f}, linear {e.linear.coverage_2sigma:.2f}",
            fontsize=9,
        )
        ax.legend(fontsize=7, loc="upper right", ncol=2)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        path = Path(out) / f"loeo_event_{e.label}.png"
        atomic_write_bytes(path, buf.getvalue())
        paths.append(path)
    return paths
