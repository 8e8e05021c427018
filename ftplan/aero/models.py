"""The aero models together (`AeroModels`), fitted from recorded maneuvers, YAML-able via
to_dict() / from_dict().

Units: rad, psf, ft, lb, lb/s (see ftplan.atmosphere).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ftplan.aero.errors import AeroFitError
from ftplan.aero.fuelflow import FlightFeatures, FuelModel
from ftplan.aero.lift import LiftModel, cl_from_load_factor, level_cl
from ftplan.aero.transition import AircraftState, TransitionFuelModel
from ftplan.aero.transition import features as transition_features
from ftplan.aero.trim import ELEVATOR_TERMS, ElevatorSchedule, TrimModel, elevator_inputs
from ftplan.core.errors import FtplanError
from ftplan.settings.types import EXCURSION_LEGS

if TYPE_CHECKING:
    from ftplan.settings import Settings

STEADY_NZ_TOLERANCE_G = 0.15  # a sample counts as steady flight if |n_z - 1| is below this


@dataclass
class AeroModels:
    """Lift, fuel and trim models fitted from the baseline maneuvers; with the ftplan cost model
    also the elevator schedule and the transition fuel model, refitted on every flown card."""

    lift: LiftModel
    fuel: FuelModel
    trim: TrimModel
    elevator: ElevatorSchedule | None = None
    transition: TransitionFuelModel | None = None
    # (P, R) rad/s the aircraft holds wings level, mean over the flown samples (ftplan
    # synthesis): the stand-in flies R ~ 7e-5 rad/s, not 0, and with the inputs scaled to the
    # baseline's min-max that small offset decides how much a flown card teaches the grid
    lateral_rads: tuple[float, float] | None = None

    @classmethod
    def fit_from_baseline(
        cls,
        frames: list[dict[str, np.ndarray]],
        settings: Settings,
        transitions: list[tuple[AircraftState, float, float]] | None = None,
    ) -> AeroModels:
        """Fit the models from recorded maneuvers, one dict of channel columns per maneuver
        (the baseline at fit-baseline; every flown maneuver when cost_model.refit).

        Needed channels: time_s, mach, qbar_psf, alpha_rad, de_rad, nz_g, alt_ft,
        fuel_flow_pps, fuel_lb (and vtrue_fps, q_rads for the ftplan forms). Weight =
        zero-fuel weight + fuel on board. Trim uses the leading and trailing steady segments
        (first/last `steady_segment_s` of each record) where |n_z - 1| < 0.15 g.
        `transitions` = (start state, target Mach, flown fuel lb) of each flown transition, for
        the energy transition model.
        """
        if not frames:
            raise AeroFitError("no baseline telemetry to fit the aero models")
        cm = settings.cost_model
        need = ("time_s", "mach", "qbar_psf", "alpha_rad", "de_rad", "nz_g", "alt_ft")
        need += ("fuel_flow_pps", "fuel_lb")
        if cm.fuel_flow in ("power", "drag") or cm.synthesis == "climb":
            need += ("vtrue_fps", "q_rads", "p_rads", "r_rads")
        cols: dict[str, list[np.ndarray]] = {k: [] for k in need}
        steady: list[np.ndarray] = []
        for i, fr in enumerate(frames):
            missing = [k for k in need if k not in fr]
            if missing:
                raise AeroFitError(
                    f"baseline maneuver {i}: missing channel(s) {', '.join(missing)}"
                )
            arrs = {k: np.asarray(fr[k], float).ravel() for k in need}
            t = arrs["time_s"] - arrs["time_s"][0] if arrs["time_s"].size else arrs["time_s"]
            seg = settings.flight.steady_segment_s
            window = (t <= seg + 1e-9) | (t >= t[-1] - seg - 1e-9) if t.size else t.astype(bool)
            steady.append(window & (np.abs(arrs["nz_g"] - 1.0) < STEADY_NZ_TOLERANCE_G))
            for k in need:
                cols[k].append(arrs[k])
        c = {k: np.concatenate(v) for k, v in cols.items()}
        steady_mask = np.concatenate(steady)
        ac = settings.aircraft
        weight = ac.zero_fuel_weight_lb + c["fuel_lb"]
        cl = cl_from_load_factor(c["nz_g"], weight, c["qbar_psf"], ac.wing_area_ft2)
        ok = c["qbar_psf"] > 1.0
        lift = LiftModel(
            mach_transition=settings.lift_model.mach_transition,
            transition_width=settings.lift_model.transition_width,
            form=cm.lift,
        ).fit(cl[ok], c["alpha_rad"][ok], c["mach"][ok])
        if cm.fuel_flow in ("power", "drag"):
            feats = [
                FlightFeatures.from_columns(fr, ac.zero_fuel_weight_lb, ac.wing_area_ft2)
                for fr in frames
            ]
            k = ac.induced_drag_k if cm.fuel_flow == "drag" else None
            if cm.fuel_flow == "drag" and k is None:
                raise AeroFitError(
                    f"cost_model.fuel_flow: drag needs the aircraft's induced_drag_k ({ac.name})"
                )
            fuel = FuelModel(lag_s=cm.engine_lag_s, max_flow_pps=cm.max_fuel_flow_pps, induced_k=k)
            fuel = fuel.fit_power(feats)
        else:
            fuel = FuelModel().fit(c["fuel_flow_pps"], c["mach"], c["alt_ft"])
        if not np.any(steady_mask):
            steady_mask = np.abs(c["nz_g"] - 1.0) < STEADY_NZ_TOLERANCE_G
        trim = TrimModel().fit(c["de_rad"][steady_mask], c["qbar_psf"][steady_mask])
        elevator = lateral = None
        if cm.synthesis == "climb":
            lateral = (float(np.nanmean(c["p_rads"])), float(np.nanmean(c["r_rads"])))
            parts = [elevator_inputs(fr, ac.mean_chord_ft) for fr in frames]
            inputs = [np.concatenate([p[j] for p in parts]) for j in range(4)]
            elevator = ElevatorSchedule().fit(c["de_rad"], *inputs)
        transition = None
        if cm.transition == "energy":
            h_ref = settings.flight.reference_altitude_ft
            prior = list(cm.transition_prior)
            sink = cm.transition_sink_prior is not None
            if sink:
                prior.append(float(cm.transition_sink_prior))
            slow = sink and cm.transition_slow_prior is not None
            if slow:
                prior.append(float(cm.transition_slow_prior))
            m_dd, legs = None, cm.transition_excursion
            if cm.transition_physics_prior is not None:
                m_dd = cm.transition_transonic_mach
                prior += [float(v) for v in cm.transition_physics_prior]
            x = np.empty((0, len(prior)))
            y = np.empty(0)
            if transitions:
                x = np.vstack([
                    transition_features(st, m1, h_ref, fuel.flow_pps(
                        m1, h_ref, 0.0, level_cl(m1, h_ref, st.weight_lb, ac.wing_area_ft2)),
                        sink, slow, m_dd, legs)
                    for st, m1, _ in transitions
                ])  # fmt: skip
                y = np.array([f for *_, f in transitions])
            transition = TransitionFuelModel(transonic_mach=m_dd, excursion=legs)
            transition = transition.fit(x, y, prior, cm.transition_prior_weight)
        return cls(lift, fuel, trim, elevator, transition, lateral)

    def to_dict(self) -> dict[str, Any]:
        """Plain numbers, YAML/JSON-able."""
        lift: dict[str, Any] = {
            "cl0": self.lift.cl0,
            "a0": self.lift.a0,
            "b0": self.lift.b0,
            "mach_transition": self.lift.mach_transition,
            "transition_width": self.lift.transition_width,
        }
        if self.lift.form != "paper":
            lift.update(form=self.lift.form, c1=self.lift.c1, a1=self.lift.a1)
        fuel: dict[str, Any] = {"beta": list(self.fuel.beta)}
        if self.fuel.lag_s:
            fuel["lag_s"] = self.fuel.lag_s
        if self.fuel.max_flow_pps is not None:
            fuel["max_flow_pps"] = self.fuel.max_flow_pps
        if self.fuel.induced_k is not None:
            fuel["induced_k"] = self.fuel.induced_k
        d: dict[str, Any] = {
            "lift": lift,
            "fuel": fuel,
            "trim": {"c0": self.trim.c0, "c1": self.trim.c1},
        }
        if self.elevator is not None:
            d["elevator"] = {"terms": list(ELEVATOR_TERMS), "coef": list(self.elevator.coef)}
        if self.transition is not None:
            d["transition"] = {"k": list(self.transition.k), "n_fitted": self.transition.n_fitted}
            if self.transition.transonic_mach is not None:
                d["transition"]["transonic_mach"] = self.transition.transonic_mach
            if self.transition.excursion != "same_mach":  # older files: same_mach
                d["transition"]["excursion"] = self.transition.excursion
        if self.lateral_rads is not None:
            d["lateral"] = {"p_rads": self.lateral_rads[0], "r_rads": self.lateral_rads[1]}
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AeroModels:
        try:
            lift = LiftModel(
                **{k: (str(v) if k == "form" else float(v)) for k, v in d["lift"].items()}
            )
            beta = tuple(float(v) for v in d["fuel"]["beta"])
            k_ind = d["fuel"].get("induced_k")
            if len(beta) != (4 if k_ind is not None else 3) and len(beta) != 5:
                raise ValueError("fuel.beta needs 3 numbers (5 for the power form, 4 for drag)")
            cap = d["fuel"].get("max_flow_pps")
            fuel = FuelModel(
                beta=beta,
                lag_s=float(d["fuel"].get("lag_s", 0.0)),
                max_flow_pps=None if cap is None else float(cap),
                induced_k=None if k_ind is None else float(k_ind),
            )
            trim = TrimModel(c0=float(d["trim"]["c0"]), c1=float(d["trim"]["c1"]))
            elevator = None
            if d.get("elevator") is not None:
                coef = tuple(float(v) for v in d["elevator"]["coef"])
                if len(coef) != len(ELEVATOR_TERMS):
                    raise ValueError(f"elevator.coef needs {len(ELEVATOR_TERMS)} numbers")
                elevator = ElevatorSchedule(coef=coef)
            transition = None
            if d.get("transition") is not None:
                k = tuple(float(v) for v in d["transition"]["k"])
                m_dd = d["transition"].get("transonic_mach")
                legs = str(d["transition"].get("excursion", "same_mach"))
                if legs not in EXCURSION_LEGS:
                    raise ValueError(f"transition.excursion {legs!r}: {', '.join(EXCURSION_LEGS)}")
                transition = TransitionFuelModel(
                    k=k,
                    n_fitted=int(d["transition"]["n_fitted"]),
                    transonic_mach=None if m_dd is None else float(m_dd),
                    excursion=legs,
                )
                if len(k) - transition.n_physics not in (4, 5, 6):
                    raise ValueError(
                        "transition.k needs 4 numbers (5 with the sink term, 6 with the slow "
                        "one; two more with transonic_mach, three with excursion separate)"
                    )
            lateral = None
            if d.get("lateral") is not None:
                lateral = (float(d["lateral"]["p_rads"]), float(d["lateral"]["r_rads"]))
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise FtplanError(f"aero models: malformed record ({e})") from None
        return cls(lift, fuel, trim, elevator, transition, lateral)
