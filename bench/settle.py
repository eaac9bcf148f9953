"""When and how fast the finest level settles: its start and ``SETTLE_DECAY`` side by side, on the
benchmark's clouds (bench/cases.py's seed, one query thread). AFTER is where every finest level's
settle starts, after a floating level too (``SETTLE_AFTER`` and ``SETTLE_AFTER_LANDING`` both; the
simulation's own rule, ``own``, is 40, and 15 after a floating level).

    .venv/bin/python bench/settle.py --runs own:0.5,own:0.35          # the eight 2k clouds
    .venv/bin/python bench/settle.py --runs own:0.5,own:0.35 --size 20000
    .venv/bin/python bench/settle.py --runs 40:0.5,25:0.5 --clouds bunny --size 20000
    .venv/bin/python bench/settle.py --clouds paper_box,coplanar4,bunny:0.005   # cloud:noise

Prints, per cloud and run, the iterations (all, and on the finest level), the Chamfer to the true
surface over the bounding-box diagonal and the process time: the figures of docs/design.md,
"Coming to rest".
"""

from __future__ import annotations

import argparse
import time

import cases
from sampling import make_cloud

from foil_addon.core import simulation
from foil_addon.core.geometry import parallel
from foil_addon.core.geometry.distance import chamfer_hausdorff

CLOUDS = "sphere,l_prism,star_prism,torus,bunny,spot,fandisk,suzanne"


OWN = (simulation.SETTLE_AFTER, simulation.SETTLE_AFTER_LANDING)


def settled(cloud, after: int | None, decay: float) -> tuple[int, int, float, float]:
    """(iterations, finest-level iterations, Chamfer / diagonal, process seconds) of one run;
    ``after`` None: the simulation's own starts."""
    starts = OWN if after is None else (after, after)
    simulation.SETTLE_AFTER, simulation.SETTLE_AFTER_LANDING = starts
    simulation.SETTLE_DECAY = decay
    t0 = time.process_time()
    sim = simulation.FoilSimulation(cloud["points"])
    for _ in sim.steps():
        pass
    seconds = time.process_time() - t0
    result = sim.result()
    chamfer = chamfer_hausdorff(result.vertices, result.faces, cloud["true_vertices"],
                                cloud["true_faces"]).chamfer / cloud["diag"]
    return sim.iteration, sim.iteration - sim.level_start, chamfer, seconds


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default="own:0.5,own:0.35", help="AFTER:DECAY,... side by side")
    ap.add_argument("--clouds", default=CLOUDS, help="names, each with an optional :noise")
    ap.add_argument("--size", type=int, default=2000)
    args = ap.parse_args(argv)
    parallel.QUERY_WORKERS = 1
    runs = [(None if a == "own" else int(a), float(d))
            for a, d in (r.split(":") for r in args.runs.split(","))]
    print("| cloud | " + " | ".join(f"after {a or 'own'}, decay {d}: iterations (finest), Chamfer, s"
                                    for a, d in runs) + " |")
    print("|---|" + "---|" * len(runs))
    for entry in args.clouds.split(","):
        name, _, noise = entry.partition(":")
        cloud = make_cloud(cases.cloud(name), args.size, float(noise or 0.0), cases.SEED)
        cells = []
        for after, decay in runs:
            its, finest, chamfer, seconds = settled(cloud, after, decay)
            cells.append(f"{its} ({finest}), {chamfer:.4g}, {seconds:.1f}")
        print(f"| {entry} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
