"""The batch command's speedup: 2 Dask workers over 1 on the benchmark's 2k clouds.

    FOIL_MODELS_DIR=../shared/models .venv/bin/python bench/batch_speedup.py [--repeats N]

Builds every cloud of bench/cases.py at 2,000 points (the fixed ones as they are, no noise) the
way bench/run.py's ``make_cloud`` does, saves each as .npy, and times the whole command
``python -m foil_addon.core batch IN -o OUT --workers W`` (cluster start-up included, default
FoilParams as in the benchmark) with W = 1 and W = 2, alternating when repeated. Prints the
speedup (wall time with 1 worker over wall time with 2) and writes
bench/results/batch/results.json. On a 2-core machine expect under 2x: the cluster's start-up
and the longest single cloud do not shrink, and the two workers share the memory bus.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

import cases as cases_mod  # noqa: E402  (bench/cases.py)
from run import make_cloud  # noqa: E402  (the benchmark's clouds, built the same way)

SIZE = 2_000
OUT = os.path.join(HERE, "results", "batch", "results.json")


def build_clouds(folder: str) -> dict:
    """{case key: points} of the 2k tier, written as folder/KEY.npy; absent models are skipped."""
    made = {}
    for spec in cases_mod.CLOUDS:
        n = None if spec.fixed else SIZE
        key = cases_mod.Case(spec, n, 0.0, ()).key
        try:
            data = make_cloud(spec, n, 0.0, cases_mod.SEED)
        except FileNotFoundError as exc:
            print(f"  {key}: {exc}", flush=True)
            continue
        np.save(os.path.join(folder, key + ".npy"), data["points"])
        made[key] = int(data["n"])
    return made


def run_batch(folder: str, out: str, workers: int) -> dict:
    command = [sys.executable, "-m", "foil_addon.core", "batch", folder, "-o", out,
               "--workers", str(workers), "-q"]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    with open(os.path.join(out, "report.json"), encoding="utf-8") as fh:
        rows = json.load(fh)["rows"]
    return {"workers": workers, "wall_s": round(wall, 2), "exit": done.returncode,
            "stderr": done.stderr[-2000:], "load_after": os.getloadavg(),
            "files": {r["input"]: {k: r[k] for k in ("status", "failure", "seconds", "vertices",
                                                      "iterations", "valid", "peak_memory_mib")}
                      for r in rows},
            "sum_file_s": round(sum(r["seconds"] or 0 for r in rows), 2)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=1, help="runs of each worker count")
    args = parser.parse_args()
    runs = []
    with tempfile.TemporaryDirectory(prefix="foil-batch-bench-") as tmp:
        folder = os.path.join(tmp, "in")
        os.makedirs(folder)
        clouds = build_clouds(folder)
        print(f"{len(clouds)} clouds of the 2k tier in {folder}", flush=True)
        for repeat in range(args.repeats):
            for workers in ((1, 2) if repeat % 2 == 0 else (2, 1)):
                load = os.getloadavg()
                run = run_batch(folder, os.path.join(tmp, f"out-{workers}-{repeat}"), workers)
                run["load_before"] = load
                runs.append(run)
                print(f"  {workers} worker(s): {run['wall_s']:.1f} s wall, {run['sum_file_s']:.1f} s "
                      f"in the files, exit {run['exit']}, load {load[0]:.1f}", flush=True)
    wall = {w: float(np.median([r["wall_s"] for r in runs if r["workers"] == w])) for w in (1, 2)}
    speedup = wall[1] / wall[2]
    result = {"speedup_2_over_1": round(speedup, 3), "median_wall_s": wall, "clouds": clouds,
              "cpu_count": os.cpu_count(), "platform": platform.platform(),
              "python": platform.python_version(), "command": " ".join(sys.argv), "runs": runs}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w", encoding="utf-8") as fh:
        json.dump(result, fh, indent=1)
    print(f"batch speedup, 2 workers over 1, {len(clouds)} clouds of 2,000 points: {speedup:.2f}x "
          f"({wall[1]:.1f} s against {wall[2]:.1f} s wall); {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
