"""Run ONE method on ONE cloud in this process, then measure its mesh; called by bench/run.py.

    python bench/worker.py --method cgal_wrap_4x --cloud OUT/clouds/sphere-2000-clean.npz \
        --out OUT/runs/sphere-2000-clean--cgal_wrap_4x [--target-vertices N] [--no-metrics]
    python bench/worker.py --metrics-server     (requests on stdin: bench/measuring.py)

Writes ``<out>.json`` (status, timings, memory, then metrics unless --no-metrics) and
``<out>.mesh.npz`` (the mesh); ``--metrics-server`` measures saved meshes into
``<out>.metrics.json``, one after the other. bench/run.py times every method first, one at a
time, then measures all the meshes (two at a time: the measurements are not timed). The JSON is
rewritten after each phase, so a process killed midway leaves what it had. Peak memory is this
process's VmHWM read right after the method returns (before any metric runs), next to the
resident size just before the method started (after the library was imported and the cloud
loaded), so the increase is the method's own.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback

import numpy as np

IMPORTS = {
    "foil": "foil_addon.core",
    "hull": "scipy.spatial",
    "cgal_wrap_2x": "CGAL.CGAL_Alpha_wrap_3",
    "cgal_wrap_4x": "CGAL.CGAL_Alpha_wrap_3",
    "o3d_poisson": "open3d",
    "o3d_bpa": "open3d",
    "o3d_alpha": "open3d",
    "pml_poisson": "pymeshlab",
    "pml_bpa": "pymeshlab",
    "gn_volume": "bpy",
    "shrinkwrap": "bpy",
    "gn_sdf": "bpy",
}


def proc_status_kib(field: str) -> int | None:
    """A ``Vm*`` line of /proc/self/status in KiB (None where /proc is absent)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def peak_kib() -> int:
    hwm = proc_status_kib("VmHWM")
    if hwm is not None:
        return hwm
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


class Record:
    def __init__(self, path: str, **fields):
        self.path = path
        self.data = dict(fields)

    def update(self, **fields):
        self.data.update(fields)
        tmp = self.path + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(self.data, fh, indent=1, default=_json_default)
        os.replace(tmp, self.path)


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def short_reason(exc: BaseException) -> str:
    """The exception's type and first line (Qhull, for one, appends a page of diagnostics)."""
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    first = lines[0] if lines else ""
    for cut in (" While executing", "  "):
        if cut in first:
            first = first[:first.index(cut)]
    return f"{type(exc).__name__}: {first}".strip()[:200]


def measure_into(rec: Record, cloud, V, F) -> None:
    """Phase 3: the measurements (bench/metrics.py, on foil_addon.core.geometry.quality), saved as they come."""
    rec.update(metrics_status="running")
    t0 = time.perf_counter()
    try:
        import metrics

        truth = None
        if "true_faces" in cloud.files and len(cloud["true_faces"]):
            truth = (np.asarray(cloud["true_vertices"], float), np.asarray(cloud["true_faces"], np.int64))
        values = metrics.measure(V, F, cloud["points"], truth, float(cloud["diag"]),
                                 progress=lambda partial: rec.update(metrics=partial))
        rec.update(metrics=values, metrics_status="ok", metrics_s=time.perf_counter() - t0)
    except BaseException as exc:  # noqa: BLE001
        rec.update(metrics_status="failed: " + short_reason(exc), metrics_s=time.perf_counter() - t0,
                   metrics_traceback=traceback.format_exc()[-2000:])


def metrics_server() -> int:
    """--metrics-server: measure saved meshes one after the other, as bench/run.py asks for them.

    Each request is a line of JSON on stdin, ``{"cloud": ..., "out": ...}``: the mesh
    ``<out>.mesh.npz`` of that cloud. The answer is a line ``done`` on the original stdout, once
    ``<out>.metrics.json`` holds the figures (or why they failed). Everything else written to
    stdout (by this process or its libraries) goes to stderr, so it cannot be mistaken for an
    answer. Ends at end of input."""
    answers = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    for line in sys.stdin:
        request = json.loads(line)
        rec = Record(request["out"] + ".metrics.json", pid=os.getpid())
        try:
            cloud = np.load(request["cloud"])
            mesh = np.load(request["out"] + ".mesh.npz")
        except Exception as exc:  # noqa: BLE001 - the answer says why
            rec.update(metrics_status="failed: " + short_reason(exc))
        else:
            measure_into(rec, cloud, mesh["vertices"], mesh["faces"])
        answers.write("done\n")
        answers.flush()
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--metrics-server", action="store_true",
                    help="measure saved meshes as requested on stdin (bench/measuring.py)")
    if ap.parse_known_args(argv)[0].metrics_server:
        return metrics_server()
    ap.add_argument("--method", required=True)
    ap.add_argument("--cloud", required=True)
    ap.add_argument("--out", required=True, help="output prefix: writes <out>.json and <out>.mesh.npz")
    ap.add_argument("--target-vertices", type=int, default=None)
    ap.add_argument("--threads", type=int, default=1, help="threads the method may use")
    ap.add_argument("--no-metrics", action="store_true", help="run the method only")
    args = ap.parse_args(argv)

    rec = Record(args.out + ".json", method=args.method, cloud=os.path.basename(args.cloud),
                 status="starting", python=sys.executable, pid=os.getpid())
    rec.update()

    cloud = np.load(args.cloud)
    points = np.ascontiguousarray(cloud["points"], dtype=np.float64)
    ctx = {"spacing": float(cloud["spacing"]), "diag": float(cloud["diag"]),
           "target_vertices": args.target_vertices, "threads": args.threads}

    # Phase 1: import the library (its own time and memory are not the method's).
    module = IMPORTS.get(args.method)
    t0 = time.perf_counter()
    try:
        import methods  # bench/methods.py

        if args.method not in methods.METHODS:
            raise KeyError(f"unknown method {args.method!r}")
        if module:
            __import__(module)
    except BaseException as exc:  # noqa: BLE001 - a missing peer is a row of the table
        rec.update(status="failed", phase="import", reason="import failed: " + short_reason(exc),
                   traceback=traceback.format_exc()[-2000:])
        return 0
    import_s = time.perf_counter() - t0
    rss_before = proc_status_kib("VmRSS")
    hwm_before = peak_kib()
    rec.update(status="running", import_s=import_s, rss_before_kib=rss_before)

    # Phase 2: the method.
    t0 = time.perf_counter()
    try:
        out = methods.METHODS[args.method].func(points, ctx)
    except methods.Unavailable as exc:      # not in this version of the library: not a failure
        rec.update(status="not run", phase="method", reason=str(exc))
        return 0
    except BaseException as exc:  # noqa: BLE001
        rec.update(status="failed", phase="method", reason=short_reason(exc),
                   wall_s=time.perf_counter() - t0, peak_kib=peak_kib(),
                   traceback=traceback.format_exc()[-2000:])
        return 0
    wall = time.perf_counter() - t0
    peak = peak_kib()
    V = np.asarray(out.vertices, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(out.faces, dtype=np.int64).reshape(-1, 3)
    np.savez(args.out + ".mesh.npz", vertices=V, faces=F)
    rec.update(status="ok", time_s=out.core_s, convert_s=out.convert_s, wall_s=wall,
               peak_kib=peak, rss_before_kib=rss_before, hwm_before_kib=hwm_before,
               peak_increase_kib=(peak - rss_before) if rss_before is not None else None,
               vertices=int(len(V)), faces=int(len(F)), extra=out.extra)
    if args.no_metrics:
        return 0

    rec.update(metrics_status="pending")
    if not args.no_metrics:
        measure_into(rec, cloud, V, F)
    return 0


if __name__ == "__main__":
    sys.exit(main())
