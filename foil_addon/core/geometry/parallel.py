"""How the core builds the k-d trees it queries, and the threads they may use (SciPy's ``workers``).

All cores by default for queries of ``PARALLEL_FROM`` points or more (smaller ones run on one
thread): the queries are the only part of a step that SciPy runs in parallel. Set
``QUERY_WORKERS = 1`` to hold a wrap to one thread, as the benchmark does for every method.
"""

from scipy.spatial import cKDTree

QUERY_WORKERS = -1
PARALLEL_FROM = 20_000   # queries: below this, starting threads costs more than it saves


def workers(n_queries: int) -> int:
    """SciPy's ``workers`` for a query of ``n_queries`` points (2 threads save nothing on 14k,
    half the time on 150k, and cost 80% extra on 500)."""
    return QUERY_WORKERS if n_queries >= PARALLEL_FROM else 1


def step_tree(x) -> cKDTree:
    """A k-d tree over positions that change every step, so it is built often and queried a few
    times: split at the middle of the range, not the median, it builds in half the time of a
    balanced tree and queries no slower (20k foil vertices: 2.8 against 4.9 ms to build)."""
    return cKDTree(x, balanced_tree=False)
