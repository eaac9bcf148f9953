"""How the core builds the k-d trees it queries, and the threads its heavy parts may use.

All cores by default for queries of ``PARALLEL_FROM`` points or more (smaller ones run on one
thread), and for the enclosure guard's point tests of ``BATCH_FROM`` points or more, in as many
slices as threads (NumPy releases the GIL in its array loops; each point's test reads only its
own row, so the results are the same to the last bit). Set ``QUERY_WORKERS = 1`` to hold a wrap
to one thread, as the benchmark does for every method. Test: tests/core/test_containment.py::
test_point_tests_in_slices_on_threads_are_the_same.
"""

import functools
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree

QUERY_WORKERS = -1
PARALLEL_FROM = 20_000   # queries: below this, starting threads costs more than it saves
BATCH_FROM = 50_000      # point tests: 20,000 took 16 ms on one thread and 15 ms on two, 35,000
                         # 46 and 22 ms, 200,000 243 and 119 ms (best of five, 2 cores)


def workers(n_queries: int) -> int:
    """SciPy's ``workers`` for a query of ``n_queries`` points (2 threads save nothing on 14k,
    half the time on 150k, and cost 80% extra on 500)."""
    return QUERY_WORKERS if n_queries >= PARALLEL_FROM else 1


def threads() -> int:
    """How many threads ``QUERY_WORKERS`` allows (-1: every core)."""
    return (os.cpu_count() or 1) if QUERY_WORKERS < 0 else max(QUERY_WORKERS, 1)


def slices(n: int) -> list[np.ndarray]:
    """``range(n)`` in order, in one slice below BATCH_FROM or on one thread, else in one slice
    per thread."""
    count = threads() if n >= BATCH_FROM else 1
    return [np.arange(n)] if count <= 1 else np.array_split(np.arange(n), count)


def run(fn, parts: list) -> list:
    """``fn(part)`` for each of ``slices``' parts, at once on the threads if there are several
    (``fn`` must not call ``run`` itself: the threads would wait on each other)."""
    if len(parts) <= 1:
        return [fn(part) for part in parts]
    return list(_pool().map(fn, parts))


@functools.cache
def _pool() -> ThreadPoolExecutor:
    """One executor for the run's slices, made on first use."""
    return ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="foil-batch")


def step_tree(x) -> cKDTree:
    """A k-d tree over positions that change every step, so it is built often and queried a few
    times: split at the middle of the range, not the median, it builds in half the time of a
    balanced tree and queries no slower (20k foil vertices: 2.8 against 4.9 ms to build)."""
    return cKDTree(x, balanced_tree=False)
