"""How the core builds the k-d trees it queries, and the threads its heavy parts may use.

All cores by default: for queries of ``PARALLEL_FROM`` points or more (smaller ones run on one
thread); for batches of ``BATCH_FROM`` rows or more (the enclosure guard's point tests, the
point-face mend, the support contact and its neighbour lists, face normals, the exact tests of face
pairs), in as many slices as threads (``in_slices``, ``run``); for independent pieces of work (the
history tests' windows of frames, the broad phase's box searches of a large mesh), one a thread at a
time (``ordered``). NumPy and SciPy's trees release the GIL in their loops, and each row or piece
reads only its own data, so the results are the same to the last bit. Set ``QUERY_WORKERS = 1`` to
hold a wrap to one thread, as the benchmark does for every method. Tests: tests/core/
test_parallel.py, test_containment.py::test_point_tests_in_slices_on_threads_are_the_same.
"""

import collections
import functools
import os
import threading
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


def slices(n: int) -> list[slice]:
    """``range(n)`` in order as ``slice`` objects: one below BATCH_FROM or on one thread, else one
    per thread (cut as ``np.array_split`` cuts: the first ones a row longer)."""
    count = threads() if n >= BATCH_FROM else 1
    if count <= 1:
        return [slice(0, n)]
    size, extra = divmod(n, count)
    ends = [k * size + min(k, extra) for k in range(count + 1)]
    return [slice(a, b) for a, b in zip(ends[:-1], ends[1:])]


_ON_POOL = threading.local()   # .busy: this thread runs one of ``run``'s parts


def in_slices(fn, n: int):
    """``fn(rows)`` for each of ``slices(n)`` (views of the rows, not copies), on the threads if
    there are several, the results (an array, or a tuple of arrays) joined in order: the same as
    one call when each row's result reads only that row.
    Test: tests/core/test_parallel.py::test_a_wrap_on_threads_is_the_wrap_on_one."""
    parts = slices(n)
    if len(parts) == 1:
        return fn(parts[0])
    found = run(fn, parts)
    if isinstance(found[0], tuple):
        return tuple(np.concatenate(column) for column in zip(*found))
    return np.concatenate(found)


def run(fn, parts: list) -> list:
    """``fn(part)`` for each of the parts (``slices``' or other), at once on the threads if there
    are several. Called from inside a part, it runs its parts one after the other: the pool's
    threads would otherwise wait on each other."""
    if len(parts) <= 1 or getattr(_ON_POOL, "busy", False):
        return [fn(part) for part in parts]
    return list(_pool().map(functools.partial(_on_pool, fn), parts))


def ordered(fn, items, at_once: int | None = None):
    """``fn(item)`` for each of ``items`` (an iterable, read as the work goes), yielded in their
    order, with up to ``at_once`` (default: ``threads()``) being worked out at a time: the
    history tests' windows, the broad phase's box searches. Inside a part, one after the other.
    Test: tests/core/test_parallel.py::test_ordered_work_comes_back_in_order."""
    count = threads() if at_once is None else at_once
    if count <= 1 or getattr(_ON_POOL, "busy", False):
        for item in items:
            yield fn(item)
        return
    pending = collections.deque()
    try:
        for item in items:
            pending.append(_pool().submit(_on_pool, fn, item))
            if len(pending) >= count:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:            # the caller stopped early: what has not started need not
        for future in pending:
            future.cancel()


def _on_pool(fn, part):
    _ON_POOL.busy = True
    try:
        return fn(part)
    finally:
        _ON_POOL.busy = False


@functools.cache
def _pool() -> ThreadPoolExecutor:
    """One executor for the run's slices, made on first use."""
    return ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="foil-batch")


def step_tree(x) -> cKDTree:
    """A k-d tree over positions that change every step, so it is built often and queried a few
    times: split at the middle of the range, not the median, it builds in half the time of a
    balanced tree and queries no slower (20k foil vertices: 2.8 against 4.9 ms to build)."""
    return cKDTree(x, balanced_tree=False)
