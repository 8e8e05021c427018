"""The GP input vector ("state"): its column order, used by every layer."""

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
