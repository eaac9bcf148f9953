"""The batch on Dask: a ``LocalCluster`` of single-threaded worker processes (one per core by
default, each with a memory limit from the core's own estimate) or an existing scheduler given by
address; one task per file, the biggest first, rows handed back as they finish.

Dask is an optional extra of the command line (``pip install "dask[distributed]"``), imported
only here. A task whose worker dies is not retried on another (allowed-failures 0 on the local
cluster): it is recorded, and the next run tries it again. Shown by tests/batch/test_batch.py.
"""

from __future__ import annotations

import logging
import os
import uuid
from contextlib import contextmanager
from pathlib import Path

from ..budget import DEFAULT_CEILING, check_memory
from ..params import FoilParams
from .discovery import Job
from .report import failed_row
from .task import MIB, wrap_file

INSTALL_HINT = ('the batch command runs on Dask: install it with '
                'python -m pip install "dask[distributed]"')
WORKER_BASE = 400 * MIB   # a worker with NumPy, SciPy, the core and Dask loaded, and room to spare
HEADROOM = 1.5            # the estimate is an average for the foil: leave room above it


class DaskMissing(RuntimeError):
    pass


def require_dask():
    """The ``distributed`` module, or DaskMissing saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise DaskMissing(INSTALL_HINT) from None
    return distributed


def memory_limit(jobs: list[Job], params: FoilParams) -> int:
    """Bytes a worker may use: the core's estimate for the biggest cloud (with fewer frames if
    the core would record fewer to fit its ceiling, the ceiling if it would refuse), and room."""
    biggest = max((job.points for job in jobs), default=0)
    try:
        need = check_memory(max(biggest, 4), params).total
    except ValueError:  # the core refuses that cloud before allocating: the others decide
        need = DEFAULT_CEILING
    return int(HEADROOM * need) + WORKER_BASE


@contextmanager
def connect(*, workers: int | None = None, scheduler: str | None = None,
            memory: int | None = None):
    """A ``distributed.Client``: on the scheduler at ``scheduler``, else on a new local cluster."""
    distributed = require_dask()
    import dask
    local = {"distributed.scheduler.allowed-failures": 0,
             "distributed.scheduler.worker-saturation": 1.0}  # no task waits behind a running one
    with dask.config.set(local if scheduler is None else {}):
        if scheduler is not None:
            with distributed.Client(scheduler) as client:
                yield client
            return
        with distributed.LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                memory_limit=memory or "auto", dashboard_address=":0",  # any free port
                silence_logs=logging.ERROR) as cluster, distributed.Client(cluster) as client:
            yield client


def run_jobs(client, jobs: list[Job], params: FoilParams, timeout: float | None, on_row,
             task=wrap_file):
    """``task(job, params, timeout)`` for every job on ``client``'s workers (``wrap_file``, or a
    ``blend.BlendTask``); ``on_row(row)`` as each one ends, done or not."""
    distributed = require_dask()
    futures, run = {}, uuid.uuid4().hex[:8]   # keys of this run only, named for the dashboard
    for job in jobs:
        future = client.submit(task, job, params, timeout, pure=False, priority=job.points,
                               key=f"foil-{Path(job.relative).name}-{run}-{len(futures)}")
        futures[future] = job
    for future in distributed.as_completed(futures):
        job = futures[future]
        try:
            row = future.result()
        except distributed.KilledWorker:
            row = failed_row(job.relative, "worker-died",
                             "the worker died while wrapping it (past its memory limit, or a crash)")
        except Exception as exc:  # noqa: BLE001  -- a task that failed outside the core's wrap
            row = failed_row(job.relative, "error", f"{type(exc).__name__}: {exc}")
        on_row(row)
        future.release()
