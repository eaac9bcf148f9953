"""What each of the foil's additions to the paper does: each one that a parameter turns off, off
alone, and all of them off (the paper's forces and topology), on the benchmark's 2k clouds.

    .venv/bin/python bench/ablation.py                   # the 2k bunny and the 2k L prism
    .venv/bin/python bench/ablation.py --clouds spot,fandisk

Prints the Markdown table of docs/design.md's "What each addition does today": Chamfer / diagonal,
min-angle 5th percentile and iterations per run (bench/metrics.measure, one query thread).
"""

from __future__ import annotations

import argparse

import cases
import metrics
from sampling import make_cloud

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry import parallel

ADDITIONS = [("`tension_only=False`", dict(tension_only=False)),
             ("`attraction=0`", dict(attraction=0.0)),
             ("`integrator=euler`", dict(integrator="euler")),
             ("`smoothing_passes=1`", dict(smoothing_passes=1)),
             ("`self_collision=False`", dict(self_collision=False)),
             ("`split_length=0`", dict(split_length=0.0)),
             ("`collapse_length=0`", dict(collapse_length=0.0)),
             ("`edge_flips=False`", dict(edge_flips=False))]
PAPER = {k: v for label, change in ADDITIONS if "self_collision" not in label
         for k, v in change.items()}
RUNS = [("every addition on (the defaults)", {}),
        ("the paper's forces and topology: every one below off but self-collision", PAPER),
        *ADDITIONS]


def measured(cloud, change: dict) -> tuple[float, float, int]:
    result = wrap(cloud["points"], FoilParams(**change))
    m = metrics.measure(result.vertices, result.faces, cloud["points"],
                        (cloud["true_vertices"], cloud["true_faces"]), cloud["diag"])
    if not (m.get("closed") and m.get("enclosed") == 1.0 and not m.get("self_intersections")):
        raise SystemExit(f"{change}: not a valid, enclosing foil: {m}")
    return m["chamfer"], m["min_angle_p5"], result.iterations


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clouds", default="bunny,l_prism")
    args = ap.parse_args(argv)
    parallel.QUERY_WORKERS = 1
    names = args.clouds.split(",")
    clouds = [make_cloud(cases.cloud(name), 2000, 0.0, cases.SEED) for name in names]
    head = " | ".join(f"2k {n}: Chamfer | min-angle p5 | iterations" for n in names)
    print(f"| run | {head} |\n|---|" + "---|---|---|" * len(names))
    for label, change in RUNS:
        cells = []
        for cloud in clouds:
            chamfer, p5, iterations = measured(cloud, change)
            cells += [f"{chamfer:.2e}", f"{p5:.1f}", str(iterations)]
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
