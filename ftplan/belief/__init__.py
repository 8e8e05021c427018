"""GP belief of the pitch-moment coefficient Cm over the 8-D flight state (paper Sec. IV-C).

mean.MorelliMean (physics-informed prior mean), kernel.Matern52ARD, scaling.InputScaling
(min-max to [0, 1], bounds fixed at fit time), gp.GPBelief (exact posterior, fit, update).
"""

from ftplan.core.state import STATE_NAMES

__all__ = ["STATE_NAMES"]
