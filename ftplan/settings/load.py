"""Settings loaded from configs/ftplan.yaml with a profile overlay (configs/profiles/*.yaml).

Loading checks types and ranges (ftplan.typedyaml), then what types alone cannot, and raises
ConfigError with one line naming the file, the field and the problem. The settings dataclasses
live in ftplan.settings; both are re-exported here.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any

from ftplan.core.boundedio import clip
from ftplan.core.errors import ConfigError
from ftplan.core.state import STATE_NAMES
from ftplan.settings.aircraft import Envelope, PitchAuthority
from ftplan.settings.limits import check_settings_limits
from ftplan.settings.typedyaml import build, read_yaml, type_hints
from ftplan.settings.types import (
    EXCURSION_LEGS,
    GP_BROADS,
    GP_KINDS,
    GP_MACH_WARPS,
    GP_NOISE_MODELS,
    GP_OPTIMIZERS,
    GP_REFITS,
    GP_SCALINGS,
    GP_TREND_COVS,
    GP_TREND_FITS,
    GP_TRENDS,
    LENGTH_SCALE_PRIORS,
    Settings,
)

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs"
DEFAULT_CONFIG = CONFIG_DIR / "ftplan.yaml"
PROFILE_DIR = CONFIG_DIR / "profiles"
DEFAULT_PROFILE = "ftplan"  # what `ftplan new` and `ftplan campaign` use unless told

# Keys older files (sortie snapshots above all) may carry that no longer mean anything: dropped
# on load with a note in Settings.notes, so an old sortie still loads (a mistyped key is still
# an error). (block, key) -> (the value that meant "off", why); None: any value. A snapshot that
# had a retired option switched on cannot be reproduced by this code: an error, not a note.
RETIRED_KEYS: dict[tuple[str, str], tuple[object, str]] = {
    ("mcts", "seed"): (
        None,
        "never read on the sortie path: each plan is seeded by the sortie "
        "(sortie.yaml seed * 1000 + card index)",
    ),
    ("gp", "mean"): ("prior", "the prior mean is the configured coefficients as given"),
    ("gp", "mean_ridge"): (None, "the ridge-refitted mean was never shipped"),
    ("cost_model", "lift_pitch_rate"): (False, "no profile fitted the pitch-rate lift"),
}


def _drop_retired(data: dict[str, Any], label: str) -> tuple[str, ...]:
    """Remove RETIRED_KEYS from the loaded mapping (in place); one note per key dropped."""
    notes = []
    for (block, key), (off, why) in RETIRED_KEYS.items():
        section = data.get(block)
        if isinstance(section, dict) and key in section:
            if off is not None and section[key] != off:
                raise ConfigError(
                    f"{label}: {block}.{key}: {clip(section[key])} is retired ({why}); "
                    f"ftplan 603cbf8 is the last version that reads it"
                )
            section = dict(section)
            section.pop(key)
            data[block] = section
            notes.append(f"{label}: {block}.{key} ignored (retired: {why})")
    return tuple(notes)


def profile_names() -> list[str]:
    """The profiles shipped in configs/profiles/ (file stems), sorted."""
    return sorted(p.stem for p in PROFILE_DIR.glob("*.yaml"))


def profile_path(name: str) -> Path:
    """configs/profiles/<name>.yaml, or a one-line ConfigError naming the choices."""
    path = PROFILE_DIR / f"{name}.yaml"
    if not name or "/" in name or not path.is_file():
        raise ConfigError(f"unknown profile {name!r}: choose from {', '.join(profile_names())}")
    return path


def parse_profiles(text: str) -> list[str]:
    """`--profiles paper,ftplan` -> ['paper', 'ftplan'] (each checked, duplicates dropped)."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    if not names:
        raise ConfigError(f"--profiles: none given: choose from {', '.join(profile_names())}")
    for n in names:
        profile_path(n)
    return list(dict.fromkeys(names))


def deep_merge(base: dict[str, Any], overlay: dict[str, Any], tp: Any = None) -> dict[str, Any]:
    """base with overlay's values; mappings merge key by key, anything else is replaced.

    With `tp` (the settings type the mapping builds) only settings blocks merge: a field whose
    value is itself a mapping (gp.length_scale_prior_overrides) is replaced whole, so that an
    overlay can say "none" with {} (the paper profile does)."""
    out = dict(base)
    hints = type_hints(tp) if tp is not None and dataclasses.is_dataclass(tp) else None
    for k, v in overlay.items():
        sub = None if hints is None else _block_type(hints.get(k))
        if isinstance(v, dict) and isinstance(out.get(k), dict) and (hints is None or sub):
            out[k] = deep_merge(out[k], v, sub)
        else:
            out[k] = v
    return out


def _block_type(tp: Any) -> Any:
    """The settings dataclass a field holds (X or X | None), else None."""
    if dataclasses.is_dataclass(tp):
        return tp
    for arg in typing.get_args(tp):
        if dataclasses.is_dataclass(arg):
            return arg
    return None


def _check_overlay_keys(tp: Any, overlay: Any, where: str, file: str) -> None:
    """An overlay may only name fields the settings have (its values are checked after the merge,
    with the base file's validation)."""
    if not (dataclasses.is_dataclass(tp) and isinstance(overlay, dict)):
        return
    hints = type_hints(tp)
    known = {f.name for f in dataclasses.fields(tp)} - {"profile", "source", "notes"}
    unknown = sorted(map(str, set(overlay) - known))
    if unknown:
        at = f"{where}: " if where else ""
        raise ConfigError(f"{file}: {at}unknown field(s) {', '.join(unknown)}")
    for k, v in overlay.items():
        _check_overlay_keys(hints[k], v, f"{where}.{k}" if where else k, file)


def profile_overlay(name: str) -> dict[str, Any]:
    """configs/profiles/<name>.yaml as a checked overlay, with `profile: name` in it."""
    ppath = profile_path(name)
    overlay = read_yaml(ppath)
    if overlay is None:  # an empty overlay (the paper profile) changes nothing
        overlay = {}
    if not isinstance(overlay, dict):
        raise ConfigError(f"{ppath}: expected a mapping at top level")
    _check_overlay_keys(Settings, overlay, "", str(ppath))
    return {**overlay, "profile": name}


def load_settings(
    path: str | Path | None = None,
    profile: str | None = None,
    overrides: dict[str, Any] | None = None,
) -> Settings:
    """Load configs/ftplan.yaml (or `path`), following its aircraft and mean-coefficient files,
    with the profile overlay configs/profiles/<profile>.yaml deep-merged over it.

    Without `profile` the file is taken as it is: the base file gives the paper's settings
    (profile "paper"), and a sortie's snapshot written by Settings.to_dict() (aircraft and
    coefficients inlined, overlay already merged) keeps the profile it records.

    `overrides` (e.g. an import map's `settings:` block) are deep-merged over the file first;
    file references in them resolve beside the file or in configs/ like the file's own.
    """
    path = Path(path) if path is not None else DEFAULT_CONFIG
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at top level")
    data = deep_merge(dict(data), overrides or {}, Settings)
    label = str(path)
    for key in ("aircraft", "mean_coefficients"):
        ref = data.get(key)
        if isinstance(ref, str):
            sub = (path.parent / ref).resolve()
            if not sub.exists():
                sub = (CONFIG_DIR / ref).resolve()
            if not sub.exists():  # name the file that refers to it and both places looked in
                raise ConfigError(
                    f"{path}: {key}: {clip(ref)} not found (looked beside this file and in "
                    f"{CONFIG_DIR})"
                )
            sub_data = read_yaml(sub)
            data[key] = sub_data
            try:
                build(type_hints(Settings)[key], sub_data, str(sub))
            except ConfigError:
                raise
    data.pop("source", None)
    notes = _drop_retired(data, str(path))
    if profile is not None:
        data = deep_merge(data, profile_overlay(profile), Settings)
        label = f"{path} + {profile_path(profile)}"  # a bad merged value may be from either
    settings: Settings = build(Settings, data, label)
    _check_semantics(settings, label)
    return dataclasses.replace(settings, source=str(path), notes=notes)


def with_fuel_budget(
    settings: Settings, budget_lb: float | None, reserve_lb: float | None = None
) -> Settings:
    """settings with a fuel budget (and reserve) set from the command line; None keeps the
    config's value."""
    fb = settings.fuel_budget
    if budget_lb is not None:
        if not (math.isfinite(budget_lb) and budget_lb > 0):
            raise ConfigError(f"--fuel-budget: must be a positive number of lb, got {budget_lb}")
        fb = dataclasses.replace(fb, budget_lb=float(budget_lb))
    if reserve_lb is not None:
        if not (math.isfinite(reserve_lb) and reserve_lb >= 0):
            raise ConfigError(f"--fuel-reserve: must be >= 0 lb, got {reserve_lb}")
        fb = dataclasses.replace(fb, reserve_lb=float(reserve_lb))
    return dataclasses.replace(settings, fuel_budget=fb)


def _check_pitch_authority(pa: PitchAuthority | None, file: str) -> None:
    if pa is None:
        return
    where = f"{file}: aircraft.pitch_authority"
    aft, fwd = pa.stick_limits
    if not aft < 0 < fwd:
        raise ConfigError(f"{where}.stick_limits: need [full aft < 0, full forward > 0]")
    a, g = pa.stick_gain_alpha_rad, pa.stick_gain
    if len(a) < 2 or len(a) != len(g) or any(x >= y for x, y in zip(a, a[1:], strict=False)):
        raise ConfigError(f"{where}: stick_gain_alpha_rad must rise, one stick_gain per point")
    if min(g) < 0:
        raise ConfigError(f"{where}.stick_gain: must be >= 0")


def _check_semantics(s: Settings, file: str) -> None:
    r = s.reward
    if r.mach_max <= r.mach_min:
        raise ConfigError(f"{file}: reward.mach_max: must exceed reward.mach_min ({r.mach_min})")
    lo, hi = s.gp.length_scale_bounds
    if not 0 < lo < hi:
        raise ConfigError(f"{file}: gp.length_scale_bounds: need 0 < low < high, got [{lo}, {hi}]")
    if s.gp.kernel != "matern52_ard":
        raise ConfigError(
            f"{file}: gp.kernel: only 'matern52_ard' is implemented, got {clip(s.gp.kernel)}"
        )
    for key, allowed in (
        ("optimizer", GP_OPTIMIZERS),
        ("kind", GP_KINDS),
        ("scaling", GP_SCALINGS),
        ("refit", GP_REFITS),
        ("length_scale_prior", LENGTH_SCALE_PRIORS),
        ("trend", GP_TRENDS),
        ("noise_model", GP_NOISE_MODELS),
        ("trend_fit", GP_TREND_FITS),
        ("trend_cov", GP_TREND_COVS),
        ("mach_warp", GP_MACH_WARPS),
        ("broad", GP_BROADS),
    ):
        if getattr(s.gp, key) not in allowed:
            raise ConfigError(f"{file}: gp.{key}: one of {', '.join(allowed)}")

    for name, (median, sd) in s.gp.length_scale_prior_overrides.items():
        if name not in STATE_NAMES:
            raise ConfigError(
                f"{file}: gp.length_scale_prior_overrides: {name!r} is not a GP input "
                f"({', '.join(STATE_NAMES)})"
            )
        if not (median > 0 and sd > 0):
            raise ConfigError(
                f"{file}: gp.length_scale_prior_overrides.{name}: need median > 0 and sd > 0"
            )
    if s.gp.length_scale_prior_overrides and s.gp.length_scale_prior == "none":
        raise ConfigError(f"{file}: gp.length_scale_prior_overrides: need a length_scale_prior")
    if s.gp.scaling == "envelope" and s.aircraft.envelope is None:
        raise ConfigError(f"{file}: gp.scaling: envelope needs an envelope: block in the aircraft")
    if s.gp.optimizer == "nelder-mead" and (s.gp.length_scale_prior != "none" or s.gp.noise_prior):
        raise ConfigError(
            f"{file}: gp.optimizer: nelder-mead fits no priors; priors need map-lbfgsb"
        )
    if s.gp.kind == "sparse" and s.gp.optimizer != "map-lbfgsb":
        raise ConfigError(f"{file}: gp.kind: sparse fits by the collapsed bound; needs map-lbfgsb")
    if s.aircraft.envelope is not None:
        for f in dataclasses.fields(Envelope):
            lo_e, hi_e = getattr(s.aircraft.envelope, f.name)
            if not lo_e < hi_e:
                raise ConfigError(f"{file}: aircraft.envelope.{f.name}: need low < high")
    if r.fuel_scale not in ("remaining", "median"):
        raise ConfigError(f"{file}: reward.fuel_scale: must be 'remaining' or 'median'")
    cm = s.cost_model
    for key, allowed in (
        ("fuel_flow", ("paper", "power", "drag")),
        ("transition", ("paper", "energy")),
        ("lift", ("paper", "mach_linear")),
        ("synthesis", ("paper", "climb")),
        ("alpha_rate", ("central", "backward")),
    ):
        if getattr(cm, key) not in allowed:
            raise ConfigError(f"{file}: cost_model.{key}: must be one of {', '.join(allowed)}")
    if len(cm.transition_prior) != 4 or min(cm.transition_prior) < 0:
        raise ConfigError(f"{file}: cost_model.transition_prior: need 4 non-negative numbers")
    _check_pitch_authority(s.aircraft.pitch_authority, file)
    if cm.transition_sink_prior is not None and not cm.transition_sink_prior >= 0:
        raise ConfigError(f"{file}: cost_model.transition_sink_prior: need null or a number >= 0")
    if cm.transition_slow_prior is not None and not (
        cm.transition_slow_prior >= 0 and cm.transition_sink_prior is not None
    ):
        raise ConfigError(
            f"{file}: cost_model.transition_slow_prior: need null, or a number >= 0 with a "
            "transition_sink_prior"
        )
    if cm.transition_excursion not in EXCURSION_LEGS:
        raise ConfigError(
            f"{file}: cost_model.transition_excursion: must be one of {', '.join(EXCURSION_LEGS)}"
        )
    tp = cm.transition_physics_prior
    n_tp = 3 if cm.transition_excursion == "separate" else 2
    if tp is not None and (len(tp) != n_tp or not min(tp) >= 0):
        why = " (transition_excursion: separate adds the transonic legs' own)" * (n_tp == 3)
        raise ConfigError(
            f"{file}: cost_model.transition_physics_prior: need null or {n_tp} numbers >= 0{why}"
        )
    if s.greedy.objective not in ("jacq", "reward"):
        raise ConfigError(f"{file}: greedy.objective: must be 'jacq' or 'reward'")
    if s.program.reward not in ("per_lb", "additive"):
        raise ConfigError(f"{file}: program.reward: must be 'per_lb' or 'additive'")
    w = s.evaluation_grid.weights
    if isinstance(w, str) and w not in ("uniform", "reachable"):
        raise ConfigError(
            f"{file}: evaluation_grid.weights: 'uniform', 'reachable' or a list of numbers"
        )
    if isinstance(s.flight.return_rate, str) and s.flight.return_rate != "gdot_up":
        raise ConfigError(f"{file}: flight.return_rate: 'gdot_up' or a rate in g/s")
    expected = set(f"t{i}" for i in range(29, 39))
    got = set(s.mean_coefficients.theta)
    if got != expected:
        raise ConfigError(
            f"{file}: mean_coefficients.theta: need exactly t29..t38, "
            f"missing {sorted(expected - got)} extra {sorted(got - expected)}"
        )
    for i, m in enumerate(s.baseline + s.fixed_card):
        if m.g_peak <= 1.0 or m.g_min >= 1.0:
            raise ConfigError(f"{file}: maneuver {i}: need g_peak > 1 > g_min")
    check_settings_limits(s, file)
