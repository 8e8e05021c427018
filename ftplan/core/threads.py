"""BLAS threading for the GP's linear algebra."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from threadpoolctl import threadpool_limits


def one_blas_thread() -> contextlib.AbstractContextManager:
    """One BLAS thread: the GP's many small solves (~60 x 60 in wIVR, ~250 x 250 per Nelder-Mead
    step) and skinny (d = 8) kernel gemms run faster, and far steadier on a busy 2-core machine,
    without per-call thread wake-ups; at n = 3,000 the one large solve loses little."""
    return threadpool_limits(1, user_api="blas")


def in_two_halves(work: Callable[[int, int], None], n: int, least: int = 1024) -> None:
    """work(lo, hi) over rows [0, n): in two fixed halves at once when n >= least, else in one
    call. numpy's matmul and ufuncs release the GIL, so each half runs on its own core with one
    BLAS thread each and nothing spins waiting (OpenBLAS's own threads did, and lost 2x on a
    loaded machine, docs/sparse-belief.md); the split is fixed, not the core count, so the
    results do not depend on the machine."""
    if n < least:
        work(0, n)
        return
    half = n // 2
    with ThreadPoolExecutor(max_workers=1) as pool:
        other = pool.submit(work, 0, half)
        work(half, n)
        other.result()  # re-raises the other half's error
