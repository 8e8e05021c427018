"""The aircraft's settings (configs/aircraft/*.yaml): inertia, load limits, the GP's envelope
ranges, the pitch control law, the flight envelope and telemetry plausibility bounds."""

from __future__ import annotations

from dataclasses import dataclass, field

from ftplan.settings.typedyaml import value_range


@dataclass(frozen=True)
class Inertia:
    ixx: float
    iyy: float = field(metadata=value_range(0.0, None, open_lo=True))
    izz: float
    ixz: float


@dataclass(frozen=True)
class LoadLimits:
    max: float
    min: float


@dataclass(frozen=True)
class Envelope:
    """Fixed physical ranges that map each GP input to [0, 1] under gp.scaling: envelope (rho
    from the altitude band through the ISA; the other entries are the state's own units)."""

    mach: tuple[float, float]
    altitude_ft: tuple[float, float]
    qbar_psf: tuple[float, float]
    p_rads: tuple[float, float]
    q_rads: tuple[float, float]
    r_rads: tuple[float, float]
    alpha_rad: tuple[float, float]
    de_rad: tuple[float, float]


@dataclass(frozen=True)
class PitchAuthority:
    """The pitch flight-control law as documented for the aircraft (aircraft YAML
    `pitch_authority:`; ftplan/aero/authority.py): with u = stick * gain(alpha),
        de / de_max = u + alpha_gain * alpha + loop_gain * (u + pitch_rate_gain * q
                      - load_gain * (n - 1)),
    clipped to +-1. A direct stick-to-stabilator aircraft has all gains 0 and gain 1."""

    stick_limits: tuple[float, float]  # (full aft, full forward); aft is negative
    stick_gain_alpha_rad: tuple[float, ...]  # breakpoints of the stick's gain vs alpha
    stick_gain: tuple[float, ...]
    alpha_gain: float = 0.0  # per rad of alpha (nose down)
    loop_gain: float = 0.0  # proportional gain of the pitch loop
    pitch_rate_gain: float = 0.0  # per rad/s
    load_gain: float = 0.0  # per g above 1


@dataclass(frozen=True)
class AircraftLimits:
    nz_max_g: float  # structural load limits (cards may not ask for more)
    nz_min_g: float
    mach_min: float  # envelope the cards must stay in
    mach_max: float
    altitude_min_ft: float
    altitude_max_ft: float
    # Telemetry plausibility only (ftplan's choice): beyond these a frame is not flight data.
    fuel_max_lb: float = 20000.0  # fuel on board can never exceed the tanks
    alpha_max_deg: float = 90.0
    rate_max_deg_s: float = 400.0  # body rates p, q, r

    @classmethod
    def of(cls, aircraft: Aircraft) -> AircraftLimits:
        """The aircraft's limits; a sortie snapshot from before `limits:` existed gets the
        load limits it does have and a generous subsonic-to-Mach-2 envelope."""
        if aircraft.limits is not None:
            return aircraft.limits
        return cls(
            nz_max_g=aircraft.load_limits_g.max,
            nz_min_g=aircraft.load_limits_g.min,
            mach_min=0.1,
            mach_max=2.0,
            altitude_min_ft=0.0,
            altitude_max_ft=60000.0,
        )

    def problems(self) -> list[str]:
        """Inconsistencies in the limits themselves."""
        out = []
        if not self.nz_max_g > 1.0 > self.nz_min_g:
            out.append(f"need nz_max_g > 1 > nz_min_g, got {self.nz_max_g}, {self.nz_min_g}")
        if not 0.0 <= self.mach_min < self.mach_max:
            out.append(f"need 0 <= mach_min < mach_max, got {self.mach_min}, {self.mach_max}")
        if not self.altitude_min_ft < self.altitude_max_ft:
            out.append("need altitude_min_ft < altitude_max_ft")
        if not (self.fuel_max_lb > 0 and self.alpha_max_deg > 0 and self.rate_max_deg_s > 0):
            out.append("fuel_max_lb, alpha_max_deg and rate_max_deg_s must be positive")
        return out


@dataclass(frozen=True)
class Aircraft:
    name: str
    wing_area_ft2: float = field(metadata=value_range(0.0, None, open_lo=True))
    mean_chord_ft: float = field(metadata=value_range(0.0, None, open_lo=True))
    zero_fuel_weight_lb: float = field(metadata=value_range(0.0, None, open_lo=True))
    inertia_slug_ft2: Inertia
    load_limits_g: LoadLimits
    stabilator_limit_rad: float = field(metadata=value_range(0.0, 1.6, open_lo=True))
    # Fuel-dependent inertia added to inertia_slug_ft2 at each sample (ftplan/inertia.py):
    # "" = none (inertia_slug_ft2 as it is), or a named model such as "t38a-sidpac-2010".
    fuel_inertia: str = ""
    # flight envelope for card validation and telemetry plausibility (ftplan/limits.py);
    # None only in sortie snapshots written before limits existed
    limits: AircraftLimits | None = None
    envelope: Envelope | None = None
    # the pitch control law, for predicting which cards the stick cannot fly (None: unknown)
    pitch_authority: PitchAuthority | None = None
    # K of the drag polar C_D = C_D0 + K C_L^2, 1 / (pi e AR): the load term of the "drag"
    # fuel-flow form (cost_model.fuel_flow; None: unknown, that form refuses to fit)
    induced_drag_k: float | None = field(default=None, metadata=value_range(0.0, 1.0, open_lo=True))
