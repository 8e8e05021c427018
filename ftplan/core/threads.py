"""BLAS threading for the GP's linear algebra."""

from __future__ import annotations

import contextlib
import os

from threadpoolctl import threadpool_limits


def one_blas_thread() -> contextlib.AbstractContextManager:
    """One BLAS thread: the GP's many small solves (~60 x 60 in wIVR, ~250 x 250 per Nelder-Mead
    step) and skinny (d = 8) kernel gemms run faster, and far steadier on a busy 2-core machine,
    without per-call thread wake-ups; at n = 3,000 the one large solve loses little."""
    return threadpool_limits(1, user_api="blas")


def all_blas_threads() -> contextlib.AbstractContextManager:
    """Every core for BLAS, unless the environment caps it (OPENBLAS_NUM_THREADS, OMP_NUM_THREADS:
    a campaign worker keeps one): the sparse plan's few large gemms and triangular solves,
    M = 1,000 by thousands of states, do divide over the cores."""
    cap = os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS")
    try:
        n = max(1, int(cap)) if cap else os.cpu_count() or 1
    except ValueError:
        n = 1
    return threadpool_limits(n, user_api="blas")
