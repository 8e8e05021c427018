"""BLAS threading for the GP's linear algebra."""

from __future__ import annotations

import contextlib

from threadpoolctl import threadpool_limits


def one_blas_thread() -> contextlib.AbstractContextManager:
    """One BLAS thread: the GP's many small solves (~60 x 60 in wIVR, ~250 x 250 per Nelder-Mead
    step) and skinny (d = 8) kernel gemms run faster, and far steadier on a busy 2-core machine,
    without per-call thread wake-ups; at n = 3,000 the one large solve loses little."""
    return threadpool_limits(1, user_api="blas")
