"""Typed settings of the stand-in, read from configs/sim.yaml (see that file for the meaning)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from ftplan.core.errors import ConfigError
from ftplan.settings import CONFIG_DIR, build, read_yaml, value_range

DEFAULT_SIM_CONFIG = CONFIG_DIR / "sim.yaml"


def _nonneg() -> dict:
    return value_range(0.0)


def _pos() -> dict:
    return value_range(0.0, open_lo=True)


@dataclass(frozen=True)
class PilotGains:
    nz_kp: float = field(metadata=_nonneg())
    nz_ki: float = field(metadata=_nonneg())
    nz_rate_ff: float = field(metadata=_nonneg())
    mach_kp: float = field(metadata=_nonneg())
    mach_ki: float = field(metadata=_nonneg())
    altitude_gain: float = field(metadata=_pos())
    max_climb_fps: float = field(metadata=_pos())
    flight_path_gain: float = field(metadata=_pos())
    transition_nz_limits: tuple[float, float] = (0.0, 2.5)
    bank_gain: float = field(default=2.0, metadata=_nonneg())


@dataclass(frozen=True)
class TransitionTolerances:
    mach_tolerance: float = field(metadata=_pos())
    altitude_tolerance_ft: float = field(metadata=_pos())
    climb_tolerance_fps: float = field(metadata=_pos())
    nz_tolerance_g: float = field(metadata=_pos())
    stable_s: float = field(metadata=_nonneg())
    time_limit_s: float = field(metadata=_pos())


@dataclass(frozen=True)
class Feasibility:
    peak_tolerance_g: float = field(metadata=_pos())


@dataclass(frozen=True)
class ExecutionNoise:
    """Scales of the pilot's seeded execution errors; all zero is a perfect pilot."""

    onset_delay_s: float = field(default=0.0, metadata=_nonneg())
    peak_g_error: float = field(default=0.0, metadata=_nonneg())
    rate_error: float = field(default=0.0, metadata=_nonneg())
    mach_hold_error: float = field(default=0.0, metadata=_nonneg())


@dataclass(frozen=True)
class SimConfig:
    pilot: PilotGains
    transition: TransitionTolerances
    feasibility: Feasibility
    execution_noise: ExecutionNoise = ExecutionNoise()

    def perfect_pilot(self) -> SimConfig:
        """The same settings with every execution error set to zero."""
        return replace(self, execution_noise=ExecutionNoise())


def load_sim_config(path: str | Path | None = None) -> SimConfig:
    path = Path(path) if path is not None else DEFAULT_SIM_CONFIG
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at top level")
    cfg: SimConfig = build(SimConfig, data, path)
    lo, hi = cfg.pilot.transition_nz_limits
    if not lo < 1.0 < hi:
        raise ConfigError(
            f"{path}: pilot.transition_nz_limits: need low < 1 < high, got [{lo}, {hi}]"
        )
    return cfg
