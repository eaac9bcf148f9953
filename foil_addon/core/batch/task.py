"""What a Dask worker does with one input: read it, wrap it, check the mesh, write the outputs
atomically and the record last, and return its report row. Every failure of the file (corrupt,
refused by the core, past its time, out of memory) becomes a failed row: the batch goes on.
Shown by tests/batch/test_batch.py.
"""

from __future__ import annotations

import hashlib
import os
import platform
import threading
import time
from pathlib import Path

import numpy as np

from ..budget import estimate
from ..fileio.pointio import read_points, write_mesh
from ..geometry import parallel
from ..geometry.quality import bbox_diagonal, edge_topology, enclosure, has_self_intersection
from ..params import FoilParams
from ..simulation import wrap
from .discovery import Job
from .report import failed_row, new_row
from .resume import write_atomically, write_record

MIB = 1 << 20
ENCLOSURE_TOL = 1e-3         # of the bounding-box diagonal: "on the surface", as in bench/metrics.py
ENCLOSURE_QUERIES = 10_000   # the enclosed share of bigger clouds is measured on a fixed subset
SAMPLE_SECONDS = 0.02        # peak memory sampling interval


class FileTimeout(Exception):
    """The file ran past ``--timeout``."""


class Deadline:
    """Checked between stages and at every simulation step (the core's callback), so a wrap
    stops within one step of its time; a single step or the set-up is not interrupted."""

    def __init__(self, seconds: float | None):
        self.seconds = seconds
        self.start = time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def check(self, _info=None) -> None:
        if self.seconds is not None and self.elapsed() > self.seconds:
            raise FileTimeout(f"ran past the time limit of {self.seconds:g} s (--timeout)")


class PeakMemory:
    """Peak resident memory of this worker process while the block runs (sampled, in MiB)."""

    def __init__(self):
        try:
            import psutil  # distributed depends on it
            self._rss = psutil.Process().memory_info
        except ImportError:
            self._rss = None
        self.peak = 0
        self._stop = threading.Event()

    def _sample(self) -> None:
        while True:
            self.peak = max(self.peak, self._rss().rss)
            if self._stop.wait(SAMPLE_SECONDS):
                return

    def __enter__(self):
        if self._rss is not None:
            self._thread = threading.Thread(target=self._sample, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc):
        if self._rss is not None:
            self._stop.set()
            self._thread.join()
        else:
            import resource
            self.peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        return False

    @property
    def mib(self) -> float:
        return round(self.peak / MIB, 1)


def mesh_checks(V, F, points) -> dict:
    """valid (closed, manifold, no self-intersection) and the enclosed share of the points."""
    closed = bool(edge_topology(F).valid_closed_manifold)
    crossing = bool(has_self_intersection(V, F))
    if len(points) > ENCLOSURE_QUERIES:
        rng = np.random.default_rng(0)
        points = points[rng.choice(len(points), ENCLOSURE_QUERIES, replace=False)]
    inside = enclosure(V, F, points, ENCLOSURE_TOL * bbox_diagonal(points))
    return {"valid": closed and not crossing, "closed_manifold": closed,
            "self_intersecting": crossing, "enclosed_share": round(float(np.mean(inside)), 6)}


def _write_frames(path, result) -> None:
    stats = {f"stats_{key}": value for key, value in result.stats.items()}
    with open(path, "wb") as fh:
        np.savez(fh, frames=result.frames, faces=result.faces, fixed=result.fixed, **stats)


def wrap_file(job: Job, params: FoilParams, timeout: float | None = None) -> dict:
    """The report row of ``job``; its outputs and record are on disk when the row says done."""
    parallel.QUERY_WORKERS = 1   # one single-threaded worker per core: no threads of its own
    worker = f"{platform.node()}:{os.getpid()}"
    deadline = Deadline(timeout)
    memory = PeakMemory()
    figures = {"worker": worker, "points": None}
    failure = "unreadable"
    try:
        with memory:
            data = Path(job.source).read_bytes()
            if hashlib.sha256(data).hexdigest() != job.sha256:
                raise ValueError("the file changed while the batch ran; run it again")
            del data
            points = read_points(job.source)
            figures["points"] = len(points)
            failure = "refused"
            figures["estimated_memory_mib"] = round(estimate(len(points), params).total / MIB, 1)
            deadline.check()
            result = wrap(points, params, callback=deadline.check)
            deadline.check()
            failure = "error"
            figures.update(mesh_checks(result.vertices, result.faces, points))
            deadline.check()
    except FileTimeout as exc:
        return failed_row(job.relative, "timeout", str(exc), seconds=round(deadline.elapsed(), 3),
                          peak_memory_mib=memory.mib, **figures)
    except MemoryError as exc:
        return failed_row(job.relative, "memory", f"out of memory: {exc}",
                          seconds=round(deadline.elapsed(), 3), **figures)
    except Exception as exc:  # noqa: BLE001  -- any failure of this file is recorded, not raised
        error = str(exc) if isinstance(exc, (ValueError, OSError)) else f"{type(exc).__name__}: {exc}"
        return failed_row(job.relative, failure, error, seconds=round(deadline.elapsed(), 3),
                          peak_memory_mib=memory.mib, **figures)
    row = new_row(job.relative, status="done", vertices=len(result.vertices),
                  faces=len(result.faces), iterations=result.iterations,
                  converged=result.converged, message=result.message,
                  seconds=round(deadline.elapsed(), 3), peak_memory_mib=memory.mib,
                  mesh=job.mesh, **figures)
    outputs = [job.mesh]
    write_atomically(job.mesh, lambda tmp: write_mesh(tmp, result.vertices, result.faces))
    if job.frames:
        write_atomically(job.frames, lambda tmp: _write_frames(tmp, result))
        outputs.append(job.frames)
    write_record(job, params.as_dict(), outputs, row)
    return row
