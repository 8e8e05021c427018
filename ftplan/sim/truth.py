"""Ground truth: the JSBSim F-16's own Cm at arbitrary GP states (evaluation only).

Never fed to the planner. Method (facts.md section 3): FCS disabled so the stabilator stays
where it is put; set ic/* (altitude from density, Mach, alpha, body rates) and
fcs/elevator-pos-rad; run_ic(); Cm = moments/m-aero-lbsft / (qbar S cbar), the moment about
the CG, exactly what the in-flight `cm_true` channel reports.

Cm could depend on two things outside the 8-D state: the CG, which the stand-in pins
(ftplan.sim.f16.pin_fuel_cg) so fuel burn does not move it, and the
leading-edge flap, which the FCS schedules from alpha and Mach; with the FCS off that
schedule (f16.xml `fcs/lef-pos-rad`, gear up, airborne) is applied here. The state's qbar
is not an input: Cm is a coefficient, and JSBSim's qbar follows from Mach and density.
"""

from __future__ import annotations

import functools

import jsbsim
import numpy as np

from ftplan.belief import STATE_NAMES
from ftplan.settings import Settings
from ftplan.sim.f16 import initial_conditions, new_exec
from ftplan.sim.truths import NOMINAL, Truth

# The GP state order has one definition; truth evaluates states in that order.
STATE_COLUMNS = STATE_NAMES


def leading_edge_flap_rad(alpha_rad: float, mach: float) -> float:
    """f16.xml `fcs/lef-pos-rad` switch in flight with the gear up (first true test wins)."""
    if alpha_rad > 0.2618:
        return 0.436
    if alpha_rad > 0.0873:
        return 0.262
    if mach > 0.9:
        return -0.0349
    return 0.0


class CmOracle:
    """One FGFDMExec with the FCS off, reused for every state (~30 us a state); it loads the
    truth's aircraft, the same file the stand-in flies (ftplan.sim.truths)."""

    def __init__(
        self, fuel_lb: float, reference_altitude_ft: float = 15000.0, truth: Truth = NOMINAL
    ) -> None:
        self.truth = truth
        self.fdm: jsbsim.FGFDMExec = new_exec(truth)
        initial_conditions(self.fdm, reference_altitude_ft, 0.7, fuel_lb)
        self.fdm["simulation/models/FGFCS/enabled"] = 0
        self.area_chord = self.fdm["metrics/Sw-sqft"] * self.fdm["metrics/cbarw-ft"]
        self._h, self._rho = self._density_table()

    def _density_table(self) -> tuple[np.ndarray, np.ndarray]:
        """JSBSim's own density vs altitude, so the altitude inversion matches its atmosphere."""
        h = np.arange(-2000.0, 60001.0, 250.0)
        rho = np.empty_like(h)
        for i, hi in enumerate(h):
            self.fdm["ic/h-sl-ft"] = hi
            self.fdm.run_ic()
            rho[i] = self.fdm["atmosphere/rho-slugs_ft3"]
        return h[::-1], rho[::-1]  # increasing density for np.interp

    def altitude_ft(self, rho_slugft3: float) -> float:
        return float(np.interp(rho_slugft3, self._rho, self._h))

    def cm(self, state: np.ndarray, lef_rad: float | None = None) -> float:
        """True Cm at one state; `lef_rad` holds the leading-edge flap instead of scheduling it."""
        mach, rho, _qbar, p, q, r, alpha, de = (float(v) for v in state)
        fdm = self.fdm
        fdm["ic/h-sl-ft"] = self.altitude_ft(rho)
        fdm["ic/mach"] = mach
        fdm["ic/alpha-rad"] = alpha
        fdm["ic/beta-rad"] = 0.0
        fdm["ic/p-rad_sec"] = p
        fdm["ic/q-rad_sec"] = q
        fdm["ic/r-rad_sec"] = r
        fdm["fcs/elevator-pos-rad"] = de
        fdm["fcs/lef-pos-rad"] = leading_edge_flap_rad(alpha, mach) if lef_rad is None else lef_rad
        fdm.run_ic()
        return float(fdm["moments/m-aero-lbsft"] / (fdm["aero/qbar-psf"] * self.area_chord))


@functools.lru_cache(maxsize=8)
def _oracle(fuel_lb: float, altitude_ft: float, truth: Truth = NOMINAL) -> CmOracle:
    return CmOracle(fuel_lb, altitude_ft, truth)


def true_cm(states: np.ndarray, settings: Settings, truth: Truth = NOMINAL) -> np.ndarray:
    """The truth's Cm at GP states (n, 8) = [mach, rho, qbar, p, q, r, alpha, de]."""
    x = np.atleast_2d(np.asarray(states, dtype=float))
    if x.shape[1] != len(STATE_COLUMNS):
        raise ValueError(f"states must be (n, 8) {STATE_COLUMNS}, got shape {x.shape}")
    oracle = _oracle(settings.flight.initial_fuel_lb, settings.flight.reference_altitude_ft, truth)
    return np.array([oracle.cm(row) for row in x])


# Central-difference steps for true_cm_gradient, in state units: 0.25 deg of alpha and of
# stabilator (the JSBSim tables are linear between breakpoints ~5 deg apart, so a step inside
# one segment gives that segment's slope; a step straddling a breakpoint gives the mean of the
# two), 0.01 rad/s of pitch rate (Cmq enters linearly).
TRUTH_STEPS = {"alpha_rad": 0.25 * np.pi / 180.0, "de_rad": 0.25 * np.pi / 180.0, "q_rads": 0.01}


def true_cm_gradient(
    states: np.ndarray,
    settings: Settings,
    dims: tuple[str, ...] = ("alpha_rad", "de_rad", "q_rads"),
    truth: Truth = NOMINAL,
) -> np.ndarray:
    """Central finite differences of the stand-in's true Cm at states (n, 8): (n, len(dims)).

    The leading-edge flap is held at its scheduled position at the centre state: its schedule is
    a switch (a jump in Cm at alpha = 5 deg, not a slope), which would otherwise swamp the
    difference quotient of any state near it, as the 1 g trim state at M0.5 is.
    """
    x = np.atleast_2d(np.asarray(states, dtype=float))
    oracle = _oracle(settings.flight.initial_fuel_lb, settings.flight.reference_altitude_ft, truth)
    out = np.empty((x.shape[0], len(dims)))
    for i, row in enumerate(x):
        lef = leading_edge_flap_rad(float(row[6]), float(row[0]))
        for j, name in enumerate(dims):
            d, h = STATE_COLUMNS.index(name), TRUTH_STEPS[name]
            up, down = row.copy(), row.copy()
            up[d] += h
            down[d] -= h
            out[i, j] = (oracle.cm(up, lef) - oracle.cm(down, lef)) / (2.0 * h)
    return out
