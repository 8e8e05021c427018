"""GP belief of the pitch-moment coefficient Cm over the 8-D flight state (paper Sec. IV-C).

mean.MorelliMean (physics-informed prior mean), kernel.Matern52ARD, scaling.InputScaling
(min-max to [0, 1], bounds fixed at fit time), gp.GPBelief (exact posterior, fit, update).
"""

STATE_NAMES: tuple[str, ...] = (
    "mach",
    "rho_slugft3",
    "qbar_psf",
    "p_rads",
    "q_rads",
    "r_rads",
    "alpha_rad",
    "de_rad",
)
"""Column order of every GP input ("state") array, eq. (state vector) of the paper."""
