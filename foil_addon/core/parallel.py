"""Threads the core's k-d tree queries may use (SciPy's ``workers``).

All cores by default: the queries are the only part of a step that SciPy runs in parallel. Set
``QUERY_WORKERS = 1`` to hold a wrap to one thread, as the benchmark does for every method.
"""

QUERY_WORKERS = -1
