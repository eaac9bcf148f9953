"""Iterations and time per level of the foil on the benchmark's clouds: what the progress estimate
(``foil_addon/core/progress.py``) assumes a level takes.

    .venv/bin/python bench/bench_levels.py --size 2000          # every 2k cloud (a few minutes)
    .venv/bin/python bench/bench_levels.py --size 20000 --json out.json

Prints one row per cloud and level: iterations, seconds, seconds per iteration, vertices at the end.
"""

from __future__ import annotations

import argparse
import json
import time

import cases  # bench/cases.py (this script's folder)
from run import make_cloud

from foil_addon.core import FoilSimulation


def levels_of(points) -> dict:
    sim = FoilSimulation(points)
    rows, last, start = {}, time.perf_counter(), time.perf_counter()
    level, first = 0, 0
    for info in sim.steps():
        now = time.perf_counter()
        row = rows.setdefault(level, {"iterations": 0, "seconds": 0.0, "vertices": 0})
        row["iterations"] += 1
        row["seconds"] += now - last
        if info.level == level:       # the step that subdivides reports the next level's size
            row["vertices"] = info.n_vertices
        last, level = now, info.level
    return {"planned_levels": sim.plan.subdivisions + 1, "total_s": time.perf_counter() - start,
            "iterations": sim.iteration, "converged": sim.converged, "levels": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=2000)
    parser.add_argument("--clouds", nargs="*", help="cloud names (default: the tier's)")
    parser.add_argument("--json", help="also write the rows here")
    args = parser.parse_args()
    tag = {2000: None, 20000: "20k"}.get(args.size, "20k")
    names = args.clouds or [c.name for c in cases.CLOUDS if not c.fixed
                            and (tag is None or tag in c.tags)]
    out = {}
    for spec in (c for c in cases.CLOUDS if c.name in names):
        cloud = make_cloud(spec, args.size, 0.0, cases.SEED)
        out[spec.name] = found = levels_of(cloud["points"])
        for index, row in sorted(found["levels"].items()):
            print(f"{spec.name:10s} {args.size:6d} level {index}/{found['planned_levels'] - 1}: "
                  f"{row['iterations']:4d} it, {row['seconds']:7.1f} s, "
                  f"{row['seconds'] / max(1, row['iterations']):.3f} s/it, "
                  f"{row['vertices']:6d} vertices", flush=True)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
