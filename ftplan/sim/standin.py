"""StandIn: a stateful JSBSim F-16 for a whole sortie, flown card by card by the automated pilot.

One aircraft per sortie: fuel burns across transitions and porpoises. Every leg (transition,
porpoise, hold) steps JSBSim at 120 Hz and emits a full telemetry frame every 1/sample_rate_hz
of simulated time to an optional `send(frame)` callback. Pacing against the wall clock (real
time or a speed factor) lives in one place, `_Pacer`; realtime=None flies as fast as possible.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, commanded_g_rate, duration_s
from ftplan.settings import Settings
from ftplan.sim.f16 import (
    F16,
    PitchSchedule,
    SimError,
    fuel_bucket,
    holds_pullup,
    pitch_schedule,
)
from ftplan.sim.pilot import Execution, MachBlend, Pilot, draw_execution
from ftplan.sim.simconfig import SimConfig, load_sim_config
from ftplan.sim.truths import NOMINAL, Truth

Frame = dict[str, float]
Send = Callable[[Frame], None] | None


@dataclass(frozen=True)
class TransitionResult:
    """The leg back to the start altitude at the card's Mach, stabilised."""

    mach_target: float
    converged: bool  # all tolerances held for stable_s before the time limit
    reason: str  # why not, when not converged
    duration_s: float
    fuel_used_lb: float
    final_mach: float
    final_alt_ft: float
    start_time_s: float
    end_time_s: float


@dataclass
class FlightResult:
    """One porpoise, from its leading steady segment to the end of its trailing one (5 Hz)."""

    maneuver: Maneuver  # the card
    execution: Execution  # the pilot's drawn execution errors
    intended: Maneuver  # the card as the pilot aimed to fly it (card + execution errors)
    frames: list[Frame]  # full telemetry frames at the sample rate, first at card t = 0
    t_s: np.ndarray  # time from the start of the card
    nz_cmd_g: np.ndarray  # the card's commanded G(t)
    nz_intended_g: np.ndarray  # what the pilot aimed for (onset delay, g and rate errors)
    nz_g: np.ndarray  # flown
    mach: np.ndarray
    m_prop_lbft: np.ndarray  # engine pitch moment (not an X-Plane channel; for Cm from Q)
    nz_rms_error_g: float  # flown vs card
    tracking_rms_error_g: float  # flown vs the pilot's intent
    mach_deviation: float  # max |M - card Mach| over the card
    final_mach: float
    fuel_used_lb: float
    duration_s: float
    feasible: bool  # the pre-flight check (pull-up trim at g_peak within stick authority)
    nz_peak_g: float  # highest Nz over the card (120 Hz, not just the 5 Hz samples)
    nz_min_g: float  # lowest Nz over the card (120 Hz)
    peak_reached: bool  # nz_peak_g came within peak_tolerance_g of the intended g_peak
    min_reached: bool  # nz_min_g came within peak_tolerance_g of the intended g_min
    stick_saturated_s: float  # time spent at a stick stop
    problems: tuple[str, ...] = field(default=())  # human-readable, empty when all is well

    @property
    def ok(self) -> bool:
        return not self.problems

    def columns(self) -> dict[str, np.ndarray]:
        """Frames as columns (channel name -> array), the shape moment.cm_from_telemetry takes."""
        return {k: np.array([f[k] for f in self.frames]) for k in self.frames[0]}


class _Pacer:
    """Holds simulated time to wall time / realtime; realtime None = as fast as possible."""

    def __init__(self, realtime: float | None, sim_t0: float) -> None:
        if realtime is not None and not realtime > 0:
            raise SimError(f"realtime speed factor must be > 0, got {realtime}")
        self.realtime = realtime
        self.sim_t0 = sim_t0
        self.wall_t0 = time.monotonic()

    def wait(self, sim_t: float) -> None:
        if self.realtime is None:
            return
        ahead = self.wall_t0 + (sim_t - self.sim_t0) / self.realtime - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)


class StandIn:
    """JSBSim F-16 trimmed level at the reference altitude, flown card by card.

    fuel_lb (default settings.flight.initial_fuel_lb = 5,000 lb, split evenly over the two
    internal tanks, externals empty; CG pinned, see ftplan.sim.f16) and mach (default: the first
    baseline card's) let a sortie resume where it left off. truth: the pitch aerodynamics flown
    (ftplan.sim.truths; default the stock F-16). realtime: None = as fast as
    possible, 1.0 = real time, 4.0 = four times faster; an attribute, changeable between legs.
    Raises SimError (one line) if the aircraft cannot be trimmed there.
    """

    def __init__(
        self,
        settings: Settings,
        sim_cfg: SimConfig | None = None,
        seed: int = 0,
        fuel_lb: float | None = None,
        mach: float | None = None,
        realtime: float | None = None,
        truth: Truth = NOMINAL,
    ) -> None:
        self.settings = settings
        self.truth = truth
        self.cfg = sim_cfg if sim_cfg is not None else load_sim_config()
        self.rng = np.random.default_rng(seed)
        self.altitude_ft = settings.flight.reference_altitude_ft
        fuel = settings.flight.initial_fuel_lb if fuel_lb is None else float(fuel_lb)
        if mach is None:
            mach = settings.baseline[0].mach if settings.baseline else 0.7
        self.f16 = F16(self.altitude_ft, float(mach), fuel, truth)
        self.dt = self.f16.dt
        self.realtime = realtime
        self.mach_target = float(mach)
        self.pilot = Pilot(self.cfg.pilot)
        self._blend = MachBlend(self.altitude_ft, truth)
        self._frame_every = max(1, round(1.0 / (settings.flight.sample_rate_hz * self.dt)))
        self._steps = 0
        self._last_sent_t = -math.inf
        self._sched: PitchSchedule | None = None  # blended feed-forward of the level-flight law

    # ------------------------------------------------------------------ state

    def frame(self) -> Frame:
        return self.f16.frame()

    @property
    def fuel_lb(self) -> float:
        return self.f16["propulsion/total-fuel-lbs"]

    @property
    def time_s(self) -> float:
        return self.f16.time_s

    def feasible(self, m: Maneuver) -> tuple[bool, str]:
        """Can the aircraft fly this card? From a steady pull-up trim at g_peak at the card's Mach:
        the trim must converge within stick authority (M0.5 at 4 g does not: ~3.2 g full aft),
        or, where it stops on the leading-edge flap's switch, converge either side of it
        (f16.holds_pullup)."""
        lim = self.settings.aircraft.load_limits_g
        if m.g_peak > lim.max or m.g_min < lim.min:
            return False, f"{m.label()}: outside the load limits {lim.min:+g}/{lim.max:+g} g"
        fuel = fuel_bucket(self.fuel_lb)
        if not holds_pullup(
            round(m.mach, 3), round(self.altitude_ft, -2), fuel, m.g_peak, self.truth
        ):
            return False, (
                f"{m.label()}: cannot reach {m.g_peak:g} g at M{m.mach:.2f} "
                "(no steady pull-up trim within stick authority)"
            )
        return True, ""

    # ------------------------------------------------------------------ stepping

    def _step(self, stick: float, throttle: float) -> Frame | None:
        """One 120 Hz step; returns the frame when this step lands on the output rate."""
        self.f16.set_controls(stick, throttle, self.pilot.wings_level(self.f16["attitude/phi-rad"]))
        self.f16.run()
        self._steps += 1
        if self._steps % self._frame_every:
            return None
        self.f16.pin_cg()
        f = self.f16.frame()
        if f["fuel_lb"] <= 1.0:
            raise SimError(f"out of fuel at t = {f['time_s']:.1f} s")
        return f

    def _emit(self, f: Frame, send: Send, pacer: _Pacer) -> None:
        pacer.wait(f["time_s"])
        self._last_sent_t = f["time_s"]
        if send is not None:
            send(f)

    def _send_unsent(self, send: Send, pacer: _Pacer) -> None:
        """Legs other than fly() leave their final frame unsent; the next leg sends it first,
        so every sample goes out once and a porpoise's stream starts at its card t = 0."""
        if self.time_s > self._last_sent_t:
            self._emit(self.f16.frame(), send, pacer)

    def _level_step(self) -> Frame | None:
        """Fly toward the reference altitude at mach_target (transition and hold law)."""
        f16, p = self.f16, self.pilot
        mach = f16["velocities/mach"]
        if self._sched is None or self._steps % 60 == 0:  # re-blend the schedule at 2 Hz
            self._sched = self._blend.at(mach, self.fuel_lb)
        s = self._sched
        n_cmd = p.altitude_nz(
            self.altitude_ft,
            f16["position/h-sl-ft"],
            f16["flight-path/gamma-rad"],
            f16["velocities/vtrue-fps"],
        )
        stick = p.pitch(s, n_cmd, 0.0, f16["accelerations/Nz"], self.dt)
        thr = p.power(s, n_cmd, self.mach_target, mach, self.dt)
        return self._step(stick, thr)

    def _level_frame(self) -> Frame:
        """Level-flight steps up to the next output sample."""
        f = None
        while f is None:
            f = self._level_step()
        return f

    _sched = None

    # ------------------------------------------------------------------ legs

    def hold(self, seconds: float, send: Send = None) -> None:
        """Keep flying steady and level (at the reference altitude and the last target Mach),
        for `seconds` rounded up to whole output samples."""
        pacer = _Pacer(self.realtime, self.time_s)
        self._sched = None
        self._send_unsent(send, pacer)
        n = max(1, math.ceil(seconds / (self._frame_every * self.dt) - 1e-9))
        for i in range(n):
            f = self._level_frame()
            if i < n - 1:
                self._emit(f, send, pacer)
            else:
                pacer.wait(f["time_s"])  # paced, sent by the next leg

    def transition(self, m: Maneuver, send: Send = None) -> TransitionResult:
        """Back to the reference altitude, acquire the card's Mach, stabilise (time-limited)."""
        tol = self.cfg.transition
        pacer = _Pacer(self.realtime, self.time_s)
        self.mach_target = m.mach
        self._sched = None
        self._send_unsent(send, pacer)
        t0, fuel0 = self.time_s, self.fuel_lb
        stable_for = 0.0
        while True:
            f = self._level_frame()
            ok = (
                abs(f["mach"] - m.mach) <= tol.mach_tolerance
                and abs(f["alt_ft"] - self.altitude_ft) <= tol.altitude_tolerance_ft
                and abs(self.f16["velocities/h-dot-fps"]) <= tol.climb_tolerance_fps
                and abs(f["nz_g"] - 1.0) <= tol.nz_tolerance_g
            )
            stable_for = stable_for + self._frame_every * self.dt if ok else 0.0
            converged = stable_for >= tol.stable_s - 1e-9
            if converged or self.time_s - t0 >= tol.time_limit_s:
                pacer.wait(f["time_s"])  # paced, sent by the next leg (the porpoise's t = 0)
                break
            self._emit(f, send, pacer)
        reason = ""
        if not converged:
            reason = (
                f"not stable at M{m.mach:.2f}/{self.altitude_ft:.0f} ft after "
                f"{tol.time_limit_s:.0f} s (M{f['mach']:.3f}, {f['alt_ft']:.0f} ft)"
            )
        return TransitionResult(
            mach_target=m.mach,
            converged=converged,
            reason=reason,
            duration_s=self.time_s - t0,
            fuel_used_lb=fuel0 - self.fuel_lb,
            final_mach=f["mach"],
            final_alt_ft=f["alt_ft"],
            start_time_s=t0,
            end_time_s=self.time_s,
        )

    def fly(self, m: Maneuver, send: Send = None) -> FlightResult:
        """Fly the porpoise from where the aircraft is (call transition(m) first).

        An infeasible card is still flown as well as the aircraft can (a real pilot would get
        real data out of it), and the result says so in `feasible` / `problems`.
        """
        flight = self.settings.flight
        feasible, why = self.feasible(m)
        execution = draw_execution(self.cfg.execution_noise, self.rng)
        aim = execution.intended(m)
        delay = execution.onset_delay_s
        end = max(duration_s(m, flight), delay + duration_s(aim, flight))
        n_frames = math.ceil(end / (self._frame_every * self.dt) - 1e-9)
        n_steps = n_frames * self._frame_every
        # The pilot's intended profile at every step, computed once (vectorised).
        t_steps = np.arange(n_steps) * self.dt
        n_aim = commanded_g(aim, flight, t_steps - delay)
        ndot_aim = np.where(t_steps >= delay, commanded_g_rate(aim, flight, t_steps - delay), 0.0)

        pacer = _Pacer(self.realtime, self.time_s)
        t0, fuel0 = self.time_s, self.fuel_lb
        # Trims at the card's Mach (not the pilot's offset one, which would defeat the cache).
        sched = pitch_schedule(m.mach, self.altitude_ft, self.fuel_lb, self.truth)
        first = self.f16.frame()
        if first["time_s"] > self._last_sent_t:  # sent already if this follows another fly()
            self._emit(first, send, pacer)
        frames = [first]
        m_prop = [self.f16["moments/m-prop-lbsft"]]
        saturated_steps = 0
        f16, p, dt = self.f16, self.pilot, self.dt
        nz_lo = nz_hi = f16["accelerations/Nz"]  # extremes at 120 Hz: 5 Hz samples cut corners
        for k in range(n_steps):
            n_cmd = float(n_aim[k])
            nz = f16["accelerations/Nz"]
            nz_lo, nz_hi = min(nz_lo, nz), max(nz_hi, nz)
            stick = p.pitch(sched, n_cmd, float(ndot_aim[k]), nz, dt)
            saturated_steps += p.saturated
            thr = p.power(sched, n_cmd, aim.mach, f16["velocities/mach"], dt)
            f = self._step(stick, thr)
            if f is not None:
                self._emit(f, send, pacer)
                frames.append(f)
                m_prop.append(f16["moments/m-prop-lbsft"])
        return self._result(
            m,
            execution,
            aim,
            frames,
            np.array(m_prop),
            t0,
            fuel0,
            (feasible, why),
            saturated_steps,
            (nz_lo, nz_hi),
        )

    def _result(
        self,
        m: Maneuver,
        execution: Execution,
        aim: Maneuver,
        frames: list[Frame],
        m_prop: np.ndarray,
        t0: float,
        fuel0: float,
        check: tuple[bool, str],
        saturated_steps: int,
        nz_range: tuple[float, float],
    ) -> FlightResult:
        flight = self.settings.flight
        t = np.array([f["time_s"] for f in frames]) - t0
        nz = np.array([f["nz_g"] for f in frames])
        mach = np.array([f["mach"] for f in frames])
        n_card = commanded_g(m, flight, t)
        n_aim = commanded_g(aim, flight, t - execution.onset_delay_s)
        feasible, why = check
        tol = self.cfg.feasibility.peak_tolerance_g
        lo, hi = nz_range
        peak_ok = hi >= aim.g_peak - tol
        min_ok = lo <= aim.g_min + tol
        stops = f" (stick at its stop {saturated_steps * self.dt:.1f} s)" if saturated_steps else ""
        problems = []
        if not feasible:
            problems.append(why)
        if not peak_ok:
            problems.append(f"peak not reached: {hi:.2f} g of {aim.g_peak:.2f} g{stops}")
        if not min_ok:
            problems.append(f"minimum not reached: {lo:.2f} g of {aim.g_min:.2f} g{stops}")
        return FlightResult(
            maneuver=m,
            execution=execution,
            intended=aim,
            frames=frames,
            t_s=t,
            nz_cmd_g=n_card,
            nz_intended_g=n_aim,
            nz_g=nz,
            mach=mach,
            m_prop_lbft=m_prop,
            nz_rms_error_g=float(np.sqrt(np.mean((nz - n_card) ** 2))),
            tracking_rms_error_g=float(np.sqrt(np.mean((nz - n_aim) ** 2))),
            mach_deviation=float(np.max(np.abs(mach - m.mach))),
            final_mach=float(mach[-1]),
            fuel_used_lb=fuel0 - self.fuel_lb,
            duration_s=float(t[-1]),
            feasible=feasible,
            nz_peak_g=hi,
            nz_min_g=lo,
            peak_reached=peak_ok,
            min_reached=min_ok,
            stick_saturated_s=saturated_steps * self.dt,
            problems=tuple(problems),
        )
