"""The JSBSim F-16 stand-in for X-Plane: aircraft, automated pilot, X-Plane-format sender, truth.

Public API (docs/architecture.md):
  StandIn(settings, sim_cfg=None, seed=0, fuel_lb=None, mach=None, realtime=None)
      .transition(m, send=None) -> TransitionResult, .fly(m, send=None) -> FlightResult,
      .hold(seconds, send=None), .feasible(m) -> (bool, reason), .frame() -> Frame
  true_cm(states (n, 8), settings) -> (n,)         ground truth, evaluation only
  XPlaneSender(host, port, cfg=None)                 .send(frame), context manager, .sent
  serve(cards, host, port, realtime=1.0, seed=0, settings=None, on_event=print, ...)
  load_sim_config(path=None) -> SimConfig            configs/sim.yaml
`import jsbsim` stays inside this package.
"""

from ftplan.sim.f16 import SimError
from ftplan.sim.sender import XPlaneSender
from ftplan.sim.serve import serve
from ftplan.sim.simconfig import SimConfig, load_sim_config
from ftplan.sim.standin import FlightResult, StandIn, TransitionResult
from ftplan.sim.truth import true_cm

__all__ = [
    "FlightResult",
    "SimConfig",
    "SimError",
    "StandIn",
    "TransitionResult",
    "XPlaneSender",
    "load_sim_config",
    "serve",
    "true_cm",
]
