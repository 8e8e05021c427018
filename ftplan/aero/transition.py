"""Transition fuel: what it costs to get from where the last maneuver left the aircraft back to
the reference altitude at the next card's Mach (the "energy" model of the ftplan profile).

The paper prices a transition as k seconds of fuel flow per knot of speed change (Sec. III),
which calls a same-Mach transition free. On the stand-in a same-Mach transition costs 8-14 lb
and one after a slow 4 g pull-up 100-600 lb: the aircraft ends the card climbing hard, and
holding Mach while the climb coasts off is a climb in afterburner. The energy model prices

    f = k_gain  W dE+ / 1e6      energy height to gain (speed up, climb back), ft-lb / 1e6
      + k_coast W h_c / 1e6      climb coasted off holding Mach, h_c = hdot0^2 / (2 g),
                                 counted when the next card is not slower (else it is a zoom)
      + k_settle mdot_level      seconds of level flow at the target Mach to settle
      + k_shed  W dE- / 1e6      energy height to shed (idle descent and deceleration)
     [+ k_sink  W max(-hdot0, 0) / 1e6   ftplan profile: the sink to arrest when the next card
                                 is at the same Mach (|dM| <= 0.02), lb per 1e6 lb ft/s]
     [+ k_slow  [next card slower]   ftplan profile: lb per deceleration (needs the sink term)]
     [+ k_trans W dE_t / 1e6         ftplan profile (issue 22): the kinetic energy gained above
                                 the drag-divergence Mach M_dd, dE_t = a^2 (M1^2 - max(M0,
                                 M_dd)^2)+ / (2 g), taken out of the k_gain term]
     [+ k_exc  mdot_level |dh0| / 100   with it: at the same Mach, seconds of level flow per
                                 100 ft off the reference altitude at the card's end: the pilot
                                 flies back at the same Mach (the vertical speed is priced by
                                 the sink and coast terms); with excursion "transonic" also
                                 before an acceleration from at or above M_dd (below)]
     [+ k_exc_t mdot_level |dh0| / 100  excursion "separate": that acceleration's excursion
                                 with a coefficient of its own]

and fits k >= 0 on the sortie's flown transitions (non-negative least squares), pulled toward
the configured prior by `transition_prior_weight` pseudo-observations per coefficient, so the
two baseline transitions already give a usable model. Energy height E = h + V^2 / (2 g).

The transonic term is flight mechanics: energy is gained at the specific excess power
Ps = (T - D) V / W, so the fuel per unit energy is mdot / (W Ps); past M_dd the wave drag rises
(the stand-in's level flow, ~ drag, goes from ~1.15 lb/s at M0.9 to ~2.15 at M1.0) and Ps falls,
so each ft-lb gained there costs more than the subsonic ones the baseline's accelerations fit
k_gain on. Without it the first transonic acceleration of a sortie was predicted 20-45% low,
and its residual, fitted into k_settle (the level flow at M1.0 is the largest), then priced
the decelerations from M1.0 at 1.4-2x what they flew (docs/cost-transfer.md).

That first transonic acceleration starts from the baseline's end, 630 ft low and sinking at
180 ft/s; the same M0.9 -> 1.0 leg flown from level (the fixed card's) cost 39-47 lb where the
transonic prior priced 73, and from 330-380 ft high 56-61 lb: on the development truths the
leg's cost beyond its energy grows with |dh0| either way, ~4.4 lb per 100 ft, as the pilot
captures the altitude in afterburner on a leg too short to absorb it (a subsonic acceleration
from M0.6-0.7 shows no such cost). Excursion "separate" (the ftplan profile) prices that with
a coefficient of its own and the transonic prior is then k_gain's; "transonic", the same legs on
the same-Mach coefficient, under-priced same-Mach repeats (docs/cost-transfer.md, round 10).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import nnls

from ftplan.core.atmosphere import G0_FPS2, KT_PER_FPS, speed_of_sound_fps

if TYPE_CHECKING:
    from ftplan.settings import RewardSettings

N_TERMS = 4  # the base model; the sink term makes 5, the deceleration term 6
# The sink term: a card that ends descending (hdot -60 to -140 ft/s after a 1.5 g/s porpoise
# on the stand-in) keeps sinking while the pilot pulls out and must climb back at the same
# Mach, where no acceleration absorbs it: same-Mach transitions flew 9-17 lb against 5-9
# predicted without it. Before a faster card the climb back is part of the acceleration, before
# a slower one the kinetic energy pays for it, so it counts only at the same Mach.
SINK_SAME_MACH = 0.02
# A typical transition's features (1e6 ft-lb, 1e6 ft-lb, lb/s, 1e6 ft-lb, 1e6 lb ft/s): the
# scale of the prior's pseudo-rows. Scaling by the data's own feature sizes instead let one
# transition with a tiny coasted climb and a large residual (M0.5 -> M1.0 after a 2 g card)
# push k_coast from 4.5 to 40, and the next plan priced a coast off a 500 ft/s climb at 3,400 lb.
TYPICAL_FEATURES = (100.0, 50.0, 1.0, 100.0, 2.0, 1.0)
TYPICAL_TRANSONIC = 75.0  # 1e6 ft-lb: M0.9 -> 1.0 at 15,000 ft and 22,000 lb
TYPICAL_EXCURSION = 2.0  # lb/s x 100 ft: 200 ft off at ~1 lb/s of level flow
# The deceleration term: slowing down, the pilot's Mach loop takes the throttle to idle, and
# the engine then spools back up to the target's level flow; on the stand-in that costs about
# the same whatever the Mach (1.0 -> 0.8: 8.3 lb, 0.8 -> 0.6: 7.1, 0.6 -> 0.5: 5.9 on seeds
# 0-7), which seconds of *level* flow at the target cannot say: the settle term fitted to both
# the decelerations and the 3-lb same-Mach transitions was 2 lb too much for the latter.


@dataclass(frozen=True)
class AircraftState:
    """Where a leg starts: the last recorded sample of the previous maneuver."""

    mach: float
    alt_ft: float
    vtrue_fps: float
    hdot_fps: float
    weight_lb: float

    @classmethod
    def level(cls, mach: float, alt_ft: float, weight_lb: float) -> AircraftState:
        return cls(mach, alt_ft, mach * float(speed_of_sound_fps(alt_ft)), 0.0, weight_lb)

    @classmethod
    def from_columns(cls, c: Mapping[str, np.ndarray], zero_fuel_lb: float) -> AircraftState:
        """The state at the last finite sample; hdot over the last second of samples."""
        t = np.asarray(c["time_s"], float)
        h = np.asarray(c["alt_ft"], float)
        ok = np.isfinite(t) & np.isfinite(h)
        t, h = t[ok], h[ok]
        hdot = 0.0
        if t.size >= 2:
            k = min(int(np.searchsorted(t, t[-1] - 1.0)), t.size - 2)
            hdot = float((h[-1] - h[k]) / (t[-1] - t[k])) if t[-1] > t[k] else 0.0

        def last(name: str) -> float:
            v = np.asarray(c[name], float)
            v = v[np.isfinite(v)]
            return float(v[-1]) if v.size else float("nan")

        return cls(
            mach=last("mach"),
            alt_ft=last("alt_ft"),
            vtrue_fps=last("vtrue_fps"),
            hdot_fps=hdot,
            weight_lb=zero_fuel_lb + last("fuel_lb"),
        )


def features(
    start: AircraftState,
    mach_to: np.ndarray | float,
    alt_ft: float,
    level_flow_pps: np.ndarray,
    sink: bool = False,
    slow: bool = False,
    transonic_mach: float | None = None,
    excursion: str = "same_mach",
) -> np.ndarray:
    """(n, 4) regressors of the energy model for legs from `start` to each target Mach; (n, 5)
    with the sink term, (n, 6) with the sink and the deceleration terms; two more (last) with
    transonic_mach = M_dd: the transonic and the excursion terms (the excursion before a
    same-Mach card, and with excursion "transonic" before an acceleration from M >= M_dd)."""
    m1 = np.atleast_1d(np.asarray(mach_to, float))
    a = float(speed_of_sound_fps(alt_ft))
    v1 = m1 * a
    e0 = start.alt_ft + start.vtrue_fps**2 / (2 * G0_FPS2)
    de = alt_ft + v1**2 / (2 * G0_FPS2) - e0
    coast = max(start.hdot_fps, 0.0) ** 2 / (2 * G0_FPS2)
    holds = m1 >= start.mach - 0.02
    w = start.weight_lb / 1e6
    gain = np.maximum(de, 0.0)
    if transonic_mach is not None:  # the part of the gain above M_dd, at most all of it
        lo = max(start.mach, transonic_mach)
        gain_t = np.minimum(a * a * np.maximum(m1 * m1 - lo * lo, 0.0) / (2 * G0_FPS2), gain)
        gain = gain - gain_t
    flow = np.broadcast_to(np.asarray(level_flow_pps, float), m1.shape)
    same = np.abs(m1 - start.mach) <= SINK_SAME_MACH
    cols = [w * gain, w * np.where(holds, coast, 0.0), flow, w * np.maximum(-de, 0.0)]
    if sink:
        cols.append(w * np.where(same, max(-start.hdot_fps, 0.0), 0.0))
    if slow:
        cols.append((m1 < start.mach - SINK_SAME_MACH).astype(float))
    if transonic_mach is not None:
        cols.append(w * gain_t)
        # an acceleration that starts at or above M_dd (the excursion's "transonic" legs)
        from_mdd = (m1 > start.mach + SINK_SAME_MACH) & (
            start.mach >= transonic_mach - SINK_SAME_MACH
        )
        x = abs(start.alt_ft - alt_ft) / 100.0  # the sink is the sink term's, a climb the coast's
        legs = same | from_mdd if excursion == "transonic" else same
        cols.append(np.where(legs, x, 0.0) * flow)
        if excursion == "separate":
            cols.append(np.where(from_mdd, x, 0.0) * flow)
    return np.column_stack(cols)


@dataclass
class TransitionFuelModel:
    """f = features @ k, k >= 0 (see the module docstring); 5 coefficients = with the sink,
    6 = with the sink and the deceleration."""

    k: tuple[float, ...] = (0.75, 4.5, 14.0, 0.02)
    n_fitted: int = 0  # flown transitions behind k
    # M_dd of the transonic term; not None also adds the excursion term (their k are the last two,
    # three with excursion "separate")
    transonic_mach: float | None = None
    excursion: str = "same_mach"  # where the excursion term counts (features)

    def fuel_lb(
        self,
        start: AircraftState,
        mach_to: np.ndarray | float,
        alt_ft: float,
        level_flow_pps: np.ndarray | float,
    ) -> np.ndarray:
        flow = np.asarray(level_flow_pps, float)
        x = features(
            start, mach_to, alt_ft, flow, self.sink, self.slow, self.transonic_mach, self.excursion
        )
        return x @ np.asarray(self.k, float)

    @property
    def n_physics(self) -> int:
        """The transonic and excursion coefficients, last in k: 0, 2, or 3 (separate)."""
        if self.transonic_mach is None:
            return 0
        return 3 if self.excursion == "separate" else 2

    @property
    def _n_base(self) -> int:  # coefficients before the transonic one
        return len(self.k) - self.n_physics

    @property
    def sink(self) -> bool:
        return self._n_base > N_TERMS

    @property
    def slow(self) -> bool:
        return self._n_base == N_TERMS + 2

    def fit(
        self,
        x: np.ndarray,
        fuel_lb: np.ndarray,
        prior: Sequence[float],
        prior_weight: float,
    ) -> TransitionFuelModel:
        """NNLS of flown fuel on the features, with sqrt(weight) * (k - prior) pseudo-rows.

        Each pseudo-row is scaled by TYPICAL_FEATURES, so the prior weighs like `prior_weight`
        typical transitions in every coefficient, however little the flown ones say of it."""
        p = np.asarray(prior, float)
        x = np.asarray(x, float).reshape(-1, p.size)
        y = np.asarray(fuel_lb, float).ravel()
        ok = np.all(np.isfinite(x), axis=1) & np.isfinite(y) & (y >= 0)
        x, y = x[ok], y[ok]
        typical = TYPICAL_FEATURES[: p.size - self.n_physics]
        if self.transonic_mach is not None:
            typical = (*typical, TYPICAL_TRANSONIC, TYPICAL_EXCURSION)
        if self.n_physics == 3:
            typical = (*typical, TYPICAL_EXCURSION)
        aug = np.sqrt(prior_weight) * np.diag(typical)
        a = np.vstack([x, aug])
        b = np.concatenate([y, aug @ p])
        k, _ = nnls(a, b)
        self.k = tuple(float(v) for v in k)
        self.n_fitted = int(y.size)
        return self


# ----------------------------------------------------------------- the paper's model (Sec. III)


def kt_per_mach(h_ft: float) -> float:
    """True-airspeed knots per unit Mach at altitude h (the ISA speed of sound)."""
    return float(speed_of_sound_fps(h_ft) * KT_PER_FPS)


def transition_fuel(
    mach_from: float,
    mach_to: np.ndarray | float,
    flow_pps: np.ndarray | float,
    kt_per_mach: float,
    reward: RewardSettings,
) -> np.ndarray:
    """f_trans = max(dU, 0) k_accel mdot + |min(dU, 0)| k_decel mdot (Sec. III), in lb, for
    one or many target Machs: the one home of this formula (search, plan and card).

    dU is the true-airspeed change in knots (kt_per_mach at the reference altitude); k_accel /
    k_decel are read as seconds of fuel flow per knot (lb per knot per lb/s), so the product is
    lb.
    """
    du = (np.asarray(mach_to, float) - mach_from) * kt_per_mach
    k = np.where(du > 0, reward.k_accel, reward.k_decel)
    return np.abs(du) * k * np.asarray(flow_pps, float)
