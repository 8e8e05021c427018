"""The program's spec (configs/spec/*.yaml): when the model of Cm is good enough to sign off.

Two parts, both on the belief alone (no truth, so they apply in flight test as on the stand-in):

- cm_2sigma: the posterior 2 sigma of Cm (latent, 2 sqrt(var) of GPBelief.predict) over the
  reachable evaluation grid (the points with weight > 0; all of them under uniform weights),
  summarised by `statistic` (max, or pNN: the NN-th percentile), at most `level`;
- derivatives: the 2 sigma half-widths of Cm_alpha, Cm_de (per rad) and Cm_qhat (evaluation/
  stability.py, along the 1 g trim line) at every Mach of the grid, each at most its band
  (null: not part of the spec).

A Mach point is met when the Cm statistic over its reachable grid points and its derivative
bands are met; the spec is met when the statistic over the whole reachable grid and every Mach
point's bands are. The program stops when it is met; so does a sortie's planning (end.yaml).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ftplan.core.boundedio import read_yaml
from ftplan.core.errors import ConfigError
from ftplan.settings.typedyaml import build, value_range

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import Settings

SPEC_DIR = Path(__file__).resolve().parents[2] / "configs" / "spec"
DEFAULT_SPEC = SPEC_DIR / "default.yaml"
SPEC_FILE = "spec.yaml"  # the snapshot in a program's folder and in each of its sorties
DERIVATIVES = ("cm_alpha", "cm_de", "cm_qhat")
_STATISTIC = re.compile(r"^(max|p(\d{1,2}(\.\d+)?))$")


@dataclass(frozen=True)
class CmLevel:
    level: float = field(metadata=value_range(0.0, None, open_lo=True))
    statistic: str = "max"  # max | pNN (e.g. p95)


@dataclass(frozen=True)
class DerivativeBands:
    """2-sigma half-widths; None: that derivative is not part of the spec."""

    cm_alpha: float | None = field(default=None, metadata=value_range(0.0, None, open_lo=True))
    cm_de: float | None = field(default=None, metadata=value_range(0.0, None, open_lo=True))
    cm_qhat: float | None = field(default=None, metadata=value_range(0.0, None, open_lo=True))


@dataclass(frozen=True)
class Spec:
    cm_2sigma: CmLevel
    derivatives: DerivativeBands = DerivativeBands()
    name: str = "spec"

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def parse_spec(data: Any, where: str | Path) -> Spec:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping with cm_2sigma: and derivatives:")
    spec: Spec = build(Spec, data, where)
    if not _STATISTIC.match(spec.cm_2sigma.statistic):
        raise ConfigError(
            f"{where}: cm_2sigma.statistic: {spec.cm_2sigma.statistic!r} is not max or pNN "
            "(a percentile, e.g. p95)"
        )
    return spec


def load_spec(path: str | Path | None = None) -> Spec:
    """A spec file (default configs/spec/default.yaml); a bad one is a one-line ConfigError."""
    path = Path(path) if path is not None else DEFAULT_SPEC
    if not path.is_file():
        raise ConfigError(f"{path}: no such spec file (see configs/spec/default.yaml)")
    return parse_spec(read_yaml(path), path)


def statistic(values: np.ndarray, name: str) -> float:
    """max, or the pNN percentile (linear interpolation between order statistics)."""
    values = np.asarray(values, float)
    if name == "max":
        return float(np.max(values))
    return float(np.percentile(values, float(name[1:])))


@dataclass(frozen=True)
class MachPoint:
    """The spec at one Mach of the grid."""

    mach: float
    n_points: int  # reachable grid points at this Mach
    cm_2sigma: float | None  # the statistic over them (None: none reachable)
    derivatives_2sigma: dict[str, float]
    met: bool


@dataclass(frozen=True)
class SpecResult:
    met: bool
    cm_2sigma: float  # the statistic over the whole reachable grid
    cm_level: float
    statistic: str
    derivatives_met: bool
    machs: tuple[MachPoint, ...]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def evaluate_spec(
    spec: Spec,
    belief: GPBelief,
    grid: np.ndarray,
    weights: np.ndarray,
    models: AeroModels,
    settings: Settings,
) -> SpecResult:
    """The spec on this belief (no truth used)."""
    from ftplan.evaluation.stability import derivative_table

    reach = np.asarray(weights, float) > 0
    _, var = belief.predict(grid)
    sigma2 = 2.0 * np.sqrt(np.maximum(var, 0.0))
    cm = spec.cm_2sigma
    overall = statistic(sigma2[reach], cm.statistic)
    table = derivative_table(belief, models, settings)
    bands = {k: getattr(spec.derivatives, k) for k in DERIVATIVES}
    machs = []
    for row in table["rows"]:
        at = reach & np.isclose(grid[:, 0], row["mach"], atol=1e-6)
        value = statistic(sigma2[at], cm.statistic) if at.any() else None
        d2 = {k: 2.0 * float(row[f"{k}_sd"]) for k in DERIVATIVES}
        ok_d = all(b is None or d2[k] <= b for k, b in bands.items())
        ok = ok_d and (value is None or value <= cm.level)
        machs.append(MachPoint(float(row["mach"]), int(at.sum()), value, d2, ok))
    deriv_ok = all(
        b is None or m.derivatives_2sigma[k] <= b for m in machs for k, b in bands.items()
    )
    return SpecResult(
        met=bool(overall <= cm.level and deriv_ok),
        cm_2sigma=overall,
        cm_level=cm.level,
        statistic=cm.statistic,
        derivatives_met=deriv_ok,
        machs=tuple(machs),
    )


def open_points(spec: Spec, result: SpecResult) -> list[str]:
    """What keeps the spec open, per Mach: e.g. ["M0.9 Cm 2σ", "M1.0 cm_alpha"]."""
    out = []
    bands = {k: getattr(spec.derivatives, k) for k in DERIVATIVES}
    for m in result.machs:
        if m.cm_2sigma is not None and m.cm_2sigma > spec.cm_2sigma.level:
            out.append(f"M{m.mach:.1f} Cm 2σ")
        out += [f"M{m.mach:.1f} {k}" for k, b in bands.items()
                if b is not None and m.derivatives_2sigma[k] > b]  # fmt: skip
    return out
