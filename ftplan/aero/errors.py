"""The aero fits' one error: baseline telemetry that cannot determine a model."""

from ftplan.core.errors import FtplanError


class AeroFitError(FtplanError):
    """Baseline telemetry is insufficient to fit an aero model."""
