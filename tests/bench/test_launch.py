"""Workers started ahead of their turn: nothing runs before the go, a cancel runs nothing, and a
run's limit counts from its go."""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

from launch import Launch  # noqa: E402

from foil_addon.core.testshapes import icosphere  # noqa: E402

# Not bench/run.py's start_worker: importing run.py registers a bare foil_addon package (_paths),
# and the Blender tests in the same session would get it instead of the add-on.
ONE_THREAD = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")


def _hull_worker(tmp_path):
    points = icosphere(2)[0]
    cloud = tmp_path / "cloud.npz"
    np.savez(cloud, points=points, spacing=0.1, diag=float(np.linalg.norm(np.ptp(points, axis=0))))
    prefix = str(tmp_path / "run")
    cmd = [sys.executable, os.path.join(BENCH, "worker.py"), "--method", "hull", "--cloud",
           str(cloud), "--out", prefix, "--no-metrics"]
    return Launch(cmd, prefix + ".log", ONE_THREAD), prefix


def _status_when_settled(prefix, launch, timeout=120.0):
    """The worker's status once it is ready or has ended."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            with open(prefix + ".json") as fh:
                status = json.load(fh).get("status")
        except (OSError, ValueError):
            status = None
        if status == "ready" or launch.proc.poll() is not None:
            return status
        time.sleep(0.05)
    raise AssertionError("the worker neither got ready nor ended")


def test_a_started_worker_stops_before_its_method_until_the_go(tmp_path):
    launch, prefix = _hull_worker(tmp_path)
    assert _status_when_settled(prefix, launch) == "ready"
    time.sleep(0.5)
    assert launch.proc.poll() is None and not os.path.exists(prefix + ".mesh.npz")
    proc, timed_out, _ = launch.go(120)
    assert proc.returncode == 0 and not timed_out
    with open(prefix + ".json") as fh:
        rec = json.load(fh)
    assert rec["status"] == "ok" and rec["faces"] == 2 * len(icosphere(2)[0]) - 4   # every vertex on the hull
    assert os.path.exists(prefix + ".mesh.npz")


def test_a_cancelled_worker_ends_without_running_its_method(tmp_path):
    launch, prefix = _hull_worker(tmp_path)
    assert _status_when_settled(prefix, launch) == "ready"
    launch.cancel()
    assert launch.proc.returncode == 0
    with open(prefix + ".json") as fh:
        assert json.load(fh)["status"] == "cancelled"
    assert not os.path.exists(prefix + ".mesh.npz")


def test_the_limit_counts_from_the_go_and_a_run_over_it_is_killed(tmp_path):
    ran = tmp_path / "ran"
    script = ("import sys, time; sys.stdin.readline(); open(sys.argv[1], 'w').close(); "
              "time.sleep(60)")
    launch = Launch([sys.executable, "-c", script, str(ran)], str(tmp_path / "log"), ONE_THREAD)
    time.sleep(1.5)                      # waiting longer than the limit before the go
    assert not ran.exists()
    proc, timed_out, seconds = launch.go(1.0)
    assert timed_out and ran.exists() and proc.returncode < 0
    assert 1.0 <= seconds < 10.0
