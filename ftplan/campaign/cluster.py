"""Campaign sorties on a Dask cluster: `ftplan campaign OUT ... --scheduler tcp://HOST:8786`,
or `--scheduler local` for a distributed.LocalCluster on this machine.

The sorties go through the cluster's concurrent.futures executor, so ftplan.campaign's
as-completed loop, progress and failure handling are the same as for the process pool. Every
worker must import the same ftplan version (checked before anything is submitted) and see OUT at
the same path (a shared disk: the client hands out absolute paths). Each sortie runs with one
BLAS thread, as in the process pool, so a sortie's numbers do not depend on where it ran.
Needs the optional `cluster` extra (dask, distributed).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
from collections.abc import Iterator
from typing import Any

from ftplan.core.errors import FtplanError

EXTRA = "pip install 'ftplan[cluster]'"
ADDRESS_SCHEMES = ("tcp://", "tls://", "ucx://", "ws://", "wss://", "inproc://")
CONNECT_TIMEOUT_S = 15


class ClusterError(FtplanError):
    """The Dask cluster cannot be used (not installed, unreachable, workers without ftplan)."""


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise ClusterError(f"--scheduler needs dask.distributed: {EXTRA}") from None
    return distributed


def worker_version() -> str:
    """Runs on each worker: the ftplan it imports."""
    import ftplan

    return ftplan.__version__


def check_workers(client: Any, address: str) -> int:
    """Number of workers; each must import this ftplan version (else a one-line error)."""
    import ftplan

    try:
        versions = client.run(worker_version)
    except Exception as e:  # ModuleNotFoundError on a worker arrives wrapped
        raise ClusterError(
            f"--scheduler {address}: a worker cannot import ftplan ({e.__class__.__name__}: "
            f"{' '.join(str(e).split())}); install it on every worker"
        ) from None
    if not versions:
        raise ClusterError(f"--scheduler {address}: no workers connected to the scheduler")
    wrong = {w: v for w, v in versions.items() if v != ftplan.__version__}
    if wrong:
        w, v = next(iter(wrong.items()))
        raise ClusterError(
            f"--scheduler {address}: worker {w} has ftplan {v}, this client {ftplan.__version__} "
            f"({len(wrong)} of {len(versions)} workers differ)"
        )
    return len(versions)


@contextlib.contextmanager
def dask_executor(scheduler: str, workers: int | None = None) -> Iterator[cf.Executor]:
    """A concurrent.futures executor on a Dask cluster, closed (and a local cluster shut down)
    on exit. scheduler: "local" (LocalCluster, `workers` single-threaded worker processes) or a
    scheduler address such as tcp://HOST:8786."""
    distributed = _distributed()
    from ftplan.campaign.run import SINGLE_THREAD_ENV, child_env

    with contextlib.ExitStack() as stack:
        if scheduler == "local":
            with child_env(SINGLE_THREAD_ENV):  # worker processes inherit one BLAS thread
                cluster = stack.enter_context(
                    distributed.LocalCluster(
                        n_workers=workers or os.cpu_count() or 1,
                        threads_per_worker=1,  # one sortie per worker process at a time
                        processes=True,
                        dashboard_address=None,
                    )
                )
            client = stack.enter_context(distributed.Client(cluster))
        elif scheduler.startswith(ADDRESS_SCHEMES):
            try:
                client = stack.enter_context(
                    distributed.Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
                )
            except (OSError, TimeoutError) as e:
                raise ClusterError(
                    f"--scheduler {scheduler}: cannot reach the scheduler "
                    f"({' '.join(str(e).split()) or e.__class__.__name__})"
                ) from None
        else:
            raise ClusterError(
                f"--scheduler {scheduler!r}: expected 'local' or an address like tcp://HOST:8786"
            )
        check_workers(client, scheduler)
        # pure=False: every submit is a new task, even for a job identical to an earlier one
        yield client.get_executor(pure=False)
