"""JSBSim's F-16 (the wheel ships aircraft/f16): initial conditions, trims, telemetry frames.

Everything that touches `jsbsim` lives in ftplan/sim. Facts the code relies on
(facts.md section 3): set lat/lon before altitude and Mach, or the airspeed is rescaled; a
failed trim raises TrimFailureError and leaves the model modified, so every trim attempt that
may fail gets a fresh FGFDMExec; fuel flow reads stale until the first run() after a trim.
"""

from __future__ import annotations

import bisect
import contextlib
import functools
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass

import jsbsim
import numpy as np

from ftplan.core.errors import FtplanError
from ftplan.sim.truths import NOMINAL, Truth, aircraft_path

MODEL = "f16"
# Internal tanks 0 and 1 hold 3,486 lb each (f16.xml); tanks 2-3 are external and stay empty.
INTERNAL_TANKS = (0, 1)
TANK_CAPACITY_LB = 3486.0
INTERNAL_CAPACITY_LB = 2 * TANK_CAPACITY_LB
TANK_DRAIN_IN = (-174.4, 5.0)  # f16.xml tank location (x, z), which JSBSim keeps as the drain
ZERO_FUEL = (17630.0, (17400 * -193.0 + 230 * -336.2) / 17630, (17400 * -5.1) / 17630)  # lb, in, in
# ftplan holds the CG where the stock model has it with 5,000 lb of internal fuel (ftplan's
# initial load): empty 17,400 lb at (-193, -5.1) in, pilot 230 lb at (-336.2, 0), fuel at
# (-174.4, 5). Burning fuel then leaves the CG, and the true Cm about it, unchanged; otherwise
# Cm drifts by ~0.01 over a sortie at high lift, and the GP's 8-D state (no CG input) would
# chase a moving target. The envelope stays the stock one (M0.5 tops out near 3.2 g).
PINNED_CG_IN = (
    (17630 * ZERO_FUEL[1] + 5000 * -174.4) / 22630,
    (17630 * ZERO_FUEL[2] + 5000 * 5.0) / 22630,
)
STICK_LIMITS = (-1.0, 0.44)  # fcs/elevator-cmd-limiter clips stick + trim to this range
_MIN_PINNED_FUEL_LB = 50.0  # below this the fuel would have to sit absurdly far aft

# Telemetry channel -> JSBSim property (units already ftplan's internal ones).
PROPERTIES = {
    "time_s": "simulation/sim-time-sec",
    "mach": "velocities/mach",
    "rho_slugft3": "atmosphere/rho-slugs_ft3",
    "qbar_psf": "aero/qbar-psf",
    "p_rads": "velocities/p-rad_sec",
    "q_rads": "velocities/q-rad_sec",
    "r_rads": "velocities/r-rad_sec",
    "alpha_rad": "aero/alpha-rad",
    "de_rad": "fcs/elevator-pos-rad",
    "nz_g": "accelerations/Nz",
    "vtrue_fps": "velocities/vtrue-fps",
    "alt_ft": "position/h-sl-ft",
    "fuel_flow_pps": "propulsion/engine/fuel-flow-rate-pps",
    "fuel_lb": "propulsion/total-fuel-lbs",
    "m_pitch_lbft": "moments/m-aero-lbsft",
    "throttle": "fcs/throttle-cmd-norm",
}


class SimError(FtplanError):
    """The stand-in could not be set up or flown (trim failure, bad initial conditions)."""


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Silence JSBSim's C++ chatter on stdout (banner, trim reports) for the duration."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # stdout replaced (pytest capture, TUI)
        fd = 1
    if fd < 0:  # Textual's print capture reports fileno() -1
        fd = 1
    sys.stdout.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


jsbsim.FGJSBBase().debug_lvl = 0  # JSBSim-wide: no banner, no load report on stdout


def new_exec(truth: Truth = NOMINAL) -> jsbsim.FGFDMExec:
    """A freshly loaded F-16 (5 ms), with the truth's pitch overlay (ftplan.sim.truths)."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    folder = aircraft_path(truth)
    if folder is not None:
        fdm.set_aircraft_path(str(folder))
    if not fdm.load_model(MODEL):
        raise SimError(f"JSBSim could not load aircraft {MODEL!r}")
    return fdm


def set_fuel(fdm: jsbsim.FGFDMExec, fuel_lb: float) -> None:
    """Split the fuel evenly over the two internal tanks (at the zero-fuel CG); externals empty."""
    if not 0.0 <= fuel_lb <= INTERNAL_CAPACITY_LB:
        raise SimError(
            f"fuel {fuel_lb:.0f} lb outside the internal capacity 0..{INTERNAL_CAPACITY_LB:.0f} lb"
        )
    for i in range(4):
        share = fuel_lb / len(INTERNAL_TANKS) if i in INTERNAL_TANKS else 0.0
        fdm[f"propulsion/tank[{i}]/contents-lbs"] = share
    pin_fuel_cg(fdm)


def pin_fuel_cg(fdm: jsbsim.FGFDMExec) -> None:
    """Place the internal fuel so the aircraft CG stays at PINNED_CG_IN.

    The fuel's CG must be x_f = x_cg + W_zf (x_cg - x_zf) / W_fuel. JSBSim puts a tank's fuel at
    drain + (contents/capacity) * (location - drain), the drain being the XML location (no
    property moves it), so each tank's location is re-solved as fuel burns (every output
    frame; in between the CG moves by < 1e-3 in). Fuel inertia follows (~1% in Iyy at 2,000 lb).
    """
    total = sum(fdm[f"propulsion/tank[{i}]/contents-lbs"] for i in INTERNAL_TANKS)
    for i in INTERNAL_TANKS:
        frac = fdm[f"propulsion/tank[{i}]/contents-lbs"] / TANK_CAPACITY_LB
        for axis, drain, zf, cg in zip(
            "xz", TANK_DRAIN_IN, ZERO_FUEL[1:], PINNED_CG_IN, strict=True
        ):
            loc = drain
            if total > _MIN_PINNED_FUEL_LB and frac > 1e-4:
                fuel_cg = cg + ZERO_FUEL[0] * (cg - zf) / total
                loc = drain + (fuel_cg - drain) / frac
            fdm[f"propulsion/tank[{i}]/{axis}-position"] = loc


def initial_conditions(
    fdm: jsbsim.FGFDMExec, altitude_ft: float, mach: float, fuel_lb: float
) -> None:
    """Wings level, gear up, engine running, speed brake in; then run_ic()."""
    fdm["ic/lat-geod-deg"] = 37.0  # before h and Mach (facts.md section 3)
    fdm["ic/long-gc-deg"] = -117.0
    fdm["ic/h-sl-ft"] = altitude_ft
    fdm["ic/mach"] = mach
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["ic/beta-deg"] = 0.0
    set_fuel(fdm, fuel_lb)
    fdm["propulsion/set-running"] = -1
    fdm["gear/gear-cmd-norm"] = 0.0
    fdm["gear/gear-pos-norm"] = 0.0
    fdm["fcs/speedbrake-cmd-norm"] = 0.0
    fdm.run_ic()


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed steady pull-up (or level flight at nz = 1) at one Mach."""

    nz_g: float
    stick: float  # total pitch command (stick + trim) the trim needed
    throttle: float
    alpha_rad: float


def _trim(fdm: jsbsim.FGFDMExec, nz_g: float) -> bool:
    """1 = steady level (silent), 3 = steady pull-up at ic/targetNlf (prints to stdout)."""
    fdm["ic/targetNlf"] = nz_g
    level = abs(nz_g - 1.0) < 1e-9
    try:
        with contextlib.nullcontext() if level else quiet():
            fdm["simulation/do_simple_trim"] = 1 if level else 3
    except jsbsim.TrimFailureError:
        return False
    return True


def pitch_command(fdm: jsbsim.FGFDMExec) -> float:
    return float(fdm["fcs/elevator-cmd-norm"] + fdm["fcs/pitch-trim-cmd-norm"])


@functools.lru_cache(maxsize=1024)
def pullup_trim(
    mach: float, altitude_ft: float, fuel_lb: float, nz_g: float, truth: Truth = NOMINAL
) -> TrimPoint | None:
    """Steady pull-up trim, None if it fails: from the shipped table where it covers the point
    (ftplan/sim/_trim_table.py, the nominal aircraft: no stdout chatter), else trimmed live."""
    tabled = tabled_trim(mach, altitude_ft, fuel_lb, nz_g) if truth.is_nominal else False
    if tabled is not False:
        return tabled
    return live_pullup_trim(mach, altitude_ft, fuel_lb, nz_g, truth)


LEF_SWITCH_BRACKET_G = 0.05  # load factor either side of a trim that failed on the flap switch


def holds_pullup(
    mach: float, altitude_ft: float, fuel_lb: float, nz_g: float, truth: Truth = NOMINAL
) -> bool:
    """Whether a steady pull-up at nz_g is within stick authority.

    JSBSim's F-16 drops its leading-edge flap as a switch at alpha > 0.0873 rad (f16.xml
    fcs/lef-pos-rad), so the trim residual jumps there: a pull-up whose trim alpha falls on the
    switch has no steady state (M0.6 / 2 g at the 2,000 lb bucket: alpha stops at 5.0 deg with
    0.38 g of nlf left) although the aircraft flies through it. A failed trim between two that
    converge LEF_SWITCH_BRACKET_G either side is that switch, not the envelope's edge: the
    stick a steady pull-up needs grows with load factor, so it is within authority in between.
    """
    if pullup_trim(mach, altitude_ft, fuel_lb, nz_g, truth) is not None:
        return True
    bracket = (nz_g - LEF_SWITCH_BRACKET_G, nz_g + LEF_SWITCH_BRACKET_G)
    return all(pullup_trim(mach, altitude_ft, fuel_lb, n, truth) is not None for n in bracket)


def tabled_trim(
    mach: float, altitude_ft: float, fuel_lb: float, nz_g: float
) -> TrimPoint | None | bool:
    """The tabled trim (None = tabled as failing), or False when the table does not cover it.

    The table is generated by `python -m ftplan.sim.trimtable` (which imports this module, so
    the lookup lives here and the generator stays a script above it)."""
    try:
        from ftplan.sim import _trim_table as t
    except ImportError:
        return False
    if jsbsim.__version__ != t.JSBSIM_VERSION or altitude_ft != t.ALTITUDE_FT:
        return False
    key = (mach, fuel_lb, nz_g)
    if key not in t.TRIMS:
        return False
    v = t.TRIMS[key]
    return None if v is None else TrimPoint(nz_g, *v)


def live_pullup_trim(
    mach: float, altitude_ft: float, fuel_lb: float, nz_g: float, truth: Truth = NOMINAL
) -> TrimPoint | None:
    """Steady pull-up trim on a fresh model (a failed trim corrupts the model); None if it fails."""
    fdm = new_exec(truth)
    initial_conditions(fdm, altitude_ft, mach, fuel_lb)
    if not _trim(fdm, nz_g):
        return None
    stick = pitch_command(fdm)
    lo, hi = STICK_LIMITS
    if not lo <= stick <= hi:  # the trim routine can exceed what the stick can command
        return None
    return TrimPoint(nz_g, stick, float(fdm["fcs/throttle-cmd-norm"]), float(fdm["aero/alpha-rad"]))


@dataclass(frozen=True)
class PitchSchedule:
    """Feed-forward stick and throttle vs load factor at one Mach, from pull-up trims.

    Between trimmed load factors the stick is interpolated linearly; beyond them it is
    extrapolated with the end slope (facts.md section 3: s_ff(n) and s'(n) from trims).
    """

    mach: float
    nz: np.ndarray
    stick: np.ndarray
    throttle: np.ndarray

    def __post_init__(self) -> None:
        # Plain-float copies: the pilot evaluates these 120 times a second, numpy is slower here.
        object.__setattr__(self, "_n", tuple(float(v) for v in self.nz))
        object.__setattr__(self, "_s", tuple(float(v) for v in self.stick))
        object.__setattr__(self, "_t", tuple(float(v) for v in self.throttle))

    def _segment(self, n: float) -> int:
        return min(max(bisect.bisect_left(self._n, n) - 1, 0), len(self._n) - 2)

    def stick_ff(self, n: float) -> float:
        return self._lin(n, self._s)

    def throttle_ff(self, n: float) -> float:
        return min(max(self._lin(n, self._t), 0.0), 1.0)

    def slope(self, n: float) -> float:
        """d stick / d nz (per g, negative: more g needs more aft stick)."""
        i, x, y = self._segment(n), self._n, self._s
        return (y[i + 1] - y[i]) / (x[i + 1] - x[i])

    def _lin(self, n: float, y: tuple[float, ...]) -> float:
        i, x = self._segment(n), self._n
        return y[i] + (y[i + 1] - y[i]) * (n - x[i]) / (x[i + 1] - x[i])


SCHEDULE_NZ = (-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0)
_FUEL_BUCKET_LB = (
    1000.0  # schedules are cached per 1,000 lb of fuel; the integrator absorbs the rest
)


def fuel_bucket(fuel_lb: float) -> float:
    """Fuel rounded to the trim-cache bucket (trims are cached per bucket, not per pound)."""
    fuel = max(_FUEL_BUCKET_LB / 2, round(fuel_lb / _FUEL_BUCKET_LB) * _FUEL_BUCKET_LB)
    return min(fuel, INTERNAL_CAPACITY_LB)


def pitch_schedule(
    mach: float, altitude_ft: float, fuel_lb: float, truth: Truth = NOMINAL
) -> PitchSchedule:
    """Schedule at (Mach, altitude, fuel bucket) of the truth's aircraft, cached per process."""
    return _schedule(round(mach, 3), round(altitude_ft, -2), fuel_bucket(fuel_lb), truth)


@functools.lru_cache(maxsize=128)
def _schedule(mach: float, altitude_ft: float, fuel_lb: float, truth: Truth) -> PitchSchedule:
    points = [pullup_trim(mach, altitude_ft, fuel_lb, n, truth) for n in SCHEDULE_NZ]
    ok = [p for p in points if p is not None]
    if len(ok) < 2 or all(abs(p.nz_g - 1.0) > 1e-9 for p in ok):
        raise SimError(f"no pull-up trims at M{mach:.2f}, {altitude_ft:.0f} ft: cannot fly there")
    return PitchSchedule(
        mach=mach,
        nz=np.array([p.nz_g for p in ok]),
        stick=np.array([p.stick for p in ok]),
        throttle=np.array([p.throttle for p in ok]),
    )


class F16:
    """One JSBSim F-16 flown by ftplan's pilot: trimmed level, pitch trim moved into the stick."""

    def __init__(
        self, altitude_ft: float, mach: float, fuel_lb: float, truth: Truth = NOMINAL
    ) -> None:
        self.truth = truth
        self.fdm = new_exec(truth)
        initial_conditions(self.fdm, altitude_ft, mach, fuel_lb)
        if not _trim(self.fdm, 1.0):
            raise SimError(f"level trim failed at M{mach:.2f}, {altitude_ft:.0f} ft")
        # The pilot owns the whole pitch command: trim -> stick (facts.md section 3).
        self.stick = pitch_command(self.fdm)
        self.throttle = float(self.fdm["fcs/throttle-cmd-norm"])
        self.fdm["fcs/pitch-trim-cmd-norm"] = 0.0
        self.set_controls(self.stick, self.throttle)
        self.dt = float(self.fdm["simulation/dt"])
        self.wing_area_ft2 = float(self.fdm["metrics/Sw-sqft"])
        self.chord_ft = float(self.fdm["metrics/cbarw-ft"])
        self.fdm.run()  # fuel flow is stale until the first run() after a trim

    def set_controls(self, stick: float, throttle: float, aileron: float = 0.0) -> None:
        self.stick, self.throttle = stick, throttle
        self.fdm["fcs/elevator-cmd-norm"] = stick
        self.fdm["fcs/throttle-cmd-norm"] = throttle
        self.fdm["fcs/aileron-cmd-norm"] = aileron

    def run(self) -> None:
        if not self.fdm.run():
            raise SimError("JSBSim stopped the simulation")

    def pin_cg(self) -> None:
        pin_fuel_cg(self.fdm)

    def __getitem__(self, prop: str) -> float:
        return float(self.fdm[prop])

    @property
    def time_s(self) -> float:
        return float(self.fdm.get_sim_time())

    def cm_true(self) -> float:
        """True Cm about the CG: aero pitch moment / (qbar S cbar) (facts.md section 3)."""
        qbar = self.fdm["aero/qbar-psf"]
        return float(self.fdm["moments/m-aero-lbsft"] / (qbar * self.wing_area_ft2 * self.chord_ft))

    def frame(self) -> dict[str, float]:
        """The full telemetry frame (ftplan channel names, internal units; time = sim time)."""
        f = {name: float(self.fdm[prop]) for name, prop in PROPERTIES.items()}
        f["cm_true"] = self.cm_true()
        f["sim_time_s"] = f["time_s"]  # the sender's clock travels in the packet (X-Plane row 1)
        return f
