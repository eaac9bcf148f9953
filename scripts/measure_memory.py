"""Measure the memory figures of foil_addon/core/budget.py on real runs (peak RSS of a fresh
process per configuration; differences between two sizes give the cost per unit).

    .venv/bin/python scripts/measure_memory.py          # prints one line per figure

Each configuration runs in its own interpreter so that one run's peak does not hide the next.
"""

from __future__ import annotations

import json
import subprocess  # only here, a development script: the add-on itself never starts processes
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHILD = """
import json, resource, sys
import numpy as np
from foil_addon.core import FoilParams, FoilSimulation
n_points, kw = json.loads(sys.argv[1])
points = np.random.default_rng(0).normal(size=(n_points, 3))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
sim = FoilSimulation(points, FoilParams(**kw))
while not sim.done:
    sim.step()
result = sim.result()
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps(dict(kib=peak - base, vertices=len(result.vertices), frames=len(result.frames))))
"""


def peak(n_points: int, **params) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps([n_points, params])],
                         cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def slope(a: dict, b: dict, key: str) -> float:
    return (b["kib"] - a["kib"]) * 1024 / (b[key] - a[key])


def main() -> None:
    few = dict(resolution=42, subdivisions=0, max_iterations=3, max_frames=2)
    p1, p2 = peak(100_000, **few), peak(400_000, **few)
    p1["points"], p2["points"] = 100_000, 400_000
    print(f"per cloud point (cloud, obstacles, trees): {slope(p1, p2, 'points'):.0f} bytes")
    foil = dict(subdivisions=0, max_iterations=3, max_frames=2)
    v1, v2 = peak(2000, resolution=10_000, **foil), peak(2000, resolution=40_000, **foil)
    print(f"per foil vertex (simulation): {slope(v1, v2, 'vertices'):.0f} bytes")
    long = dict(resolution=20_000, subdivisions=0, max_iterations=150, epsilon=1e-12,
                record_every=1)
    f1, f2 = peak(2000, max_frames=10, **long), peak(2000, max_frames=150, **long)
    per_frame = slope(f1, f2, "frames")
    print(f"per recorded frame: {per_frame:.0f} bytes = {per_frame / f2['vertices']:.1f} bytes "
          f"per vertex per frame ({f1['frames']} vs {f2['frames']} frames)")
    print(json.dumps(dict(points=[p1, p2], vertices=[v1, v2], frames=[f1, f2])))


if __name__ == "__main__":
    main()
