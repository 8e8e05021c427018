"""One exception family for user-facing problems; the CLI maps it to one line and exit code."""


class FtplanError(Exception):
    """A problem the user can fix (bad input, wrong phase, corrupt file). Message is one line."""

    exit_code = 2


class ConfigError(FtplanError):
    """A configuration file is missing, malformed or out of range. Message names file and field."""


class SortieError(FtplanError):
    """A sortie folder is missing, corrupt, or the command is run in the wrong phase."""


class NumericalError(FtplanError):
    """A numerical step failed (e.g. Cholesky still not positive definite after jitter)."""

    exit_code = 3
