"""Iterations and time per level of the foil on the benchmark's clouds: what the progress estimate
(``foil_addon/core/progress.py``) assumes a level takes.

    .venv/bin/python bench/bench_levels.py --size 2000          # every 2k cloud (a few minutes)
    .venv/bin/python bench/bench_levels.py --size 20000 --json out.json
    .venv/bin/python bench/bench_levels.py --replay out.json        # how the progress bar would fare

Prints one row per cloud and level: iterations, seconds, seconds per iteration, vertices at the end.
``--replay`` feeds the runs of such a file (each level's iterations at its mean time) to
``ProgressEstimate`` and prints how far the fraction shown strays from the share of time spent.
"""

from __future__ import annotations

import argparse
import json
import time

import cases  # bench/cases.py (this script's folder)
from run import make_cloud

import numpy as np

from foil_addon.core import FoilSimulation
from foil_addon.core.model.levels import Plan
from foil_addon.core.progress import ProgressEstimate
from foil_addon.core.simulation import StepInfo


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
    return {"points": len(sim.cloud.points), "planned_levels": sim.plan.subdivisions + 1,
            "total_s": time.perf_counter() - start,
            "iterations": sim.iteration, "converged": sim.converged, "levels": rows}


def replay(path: str) -> None:
    for name, run in json.load(open(path)).items():
        levels = {int(k): row for k, row in run["levels"].items()}
        steps = [(k, row["seconds"] / row["iterations"], row["vertices"])
                 for k, row in sorted(levels.items()) for _ in range(row["iterations"])]
        est = ProgressEstimate(Plan(levels[0]["vertices"], run["planned_levels"] - 1, 0), 4000,
                               run["points"])
        spent = np.cumsum([s for _, s, _ in steps]) / sum(s for _, s, _ in steps)
        stray = []
        for i, (_level, seconds, _vertices) in enumerate(steps):
            shown, n = steps[min(i + 1, len(steps) - 1)][::2]  # the step reports the next level
            est.update(StepInfo(i + 1, shown, 0.0, 0, n, False, i + 1 == len(steps)), seconds)
            stray.append(est.fraction - spent[i])
        half = stray[int(np.searchsorted(spent, 0.5))]
        print(f"{name:10s} {len(steps):4d} it: fraction - time share {min(stray[:-1]):+.2f} .. "
              f"{max(stray[:-1]):+.2f}, {half:+.2f} at half the time")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=2000)
    parser.add_argument("--clouds", nargs="*", help="cloud names (default: the tier's)")
    parser.add_argument("--json", help="also write the rows here")
    parser.add_argument("--replay", help="a --json file to feed to the progress estimate")
    args = parser.parse_args()
    if args.replay:
        return replay(args.replay)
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
