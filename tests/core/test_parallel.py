"""The thread pool the core's large batches share (geometry/parallel.py)."""

import threading
import time

from foil_addon.core.geometry import parallel


def test_parts_that_run_parts_run_them_on_their_own_thread(monkeypatch):
    """A part (a window of history tests) whose work calls ``run`` again (its exact tests) runs
    those parts itself, one after the other: handed to the pool, whose threads all hold an outer
    part, they would wait for ever."""
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 2)

    def outer(part):
        inner = parallel.run(lambda _: threading.current_thread().name, [0, 1, 2])
        return threading.current_thread().name, inner

    found = []
    caller = threading.Thread(target=lambda: found.extend(parallel.run(outer, ["a", "b"])),
                              daemon=True)
    caller.start()
    caller.join(timeout=30)
    assert not caller.is_alive(), "nested parts waited on each other"
    assert len(found) == 2
    for name, inner in found:
        assert name.startswith("foil-batch") and inner == [name] * 3


def test_ordered_work_comes_back_in_order(monkeypatch):
    """Items are worked out on the pool, no more than ``at_once`` started ahead of the one the
    caller waits for, and come back in their order however long each takes; a caller that
    stops early leaves what had not started unstarted."""
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 2)
    started, lock = [], threading.Lock()

    def work(k):
        with lock:
            started.append(k)
        time.sleep(0.02 * (k % 3))           # later items often finish first
        return k * k, threading.current_thread().name

    got = list(parallel.ordered(work, range(9), at_once=3))
    assert [value for value, _ in got] == [k * k for k in range(9)]
    assert all(name.startswith("foil-batch") for _, name in got)
    started.clear()
    results = parallel.ordered(work, range(50), at_once=2)
    assert next(results)[0] == 0
    results.close()
    time.sleep(0.2)                        # time enough for anything left queued to start
    assert len(started) <= 2


def test_a_wrap_on_threads_is_the_wrap_on_one(monkeypatch):
    """Every batch that may take the threads (point tests, the mend, the support contact's
    lists, face normals, exact face tests, history windows, box searches) reads only its own
    rows or pieces: with every batch sliced, a wrap on three threads is the wrap on one, to the
    last bit."""
    import numpy as np
    from foil_testkit import clouds
    from foil_testkit.threads import recorded_runs
    from foil_addon.core import FoilParams, wrap
    points = clouds.l_prism(600).points
    params = FoilParams(target_vertices=900)
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 1)
    one = wrap(points, params)
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 3)
    monkeypatch.setattr(parallel, "BATCH_FROM", 40)
    sliced = recorded_runs(monkeypatch)
    three = wrap(points, params)
    assert sliced.count(3) > 100
    assert np.array_equal(three.vertices, one.vertices)
    assert np.array_equal(three.faces, one.faces)
    assert np.array_equal(three.frames, one.frames)
