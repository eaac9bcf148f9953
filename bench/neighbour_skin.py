"""Which list size and skin make the contacts' neighbour lists cheapest: one foil run, whose every
support-contact query is also answered by lists of other sizes and skins and by the k-d tree alone.

    .venv/bin/python bench/neighbour_skin.py                  # the 20k bunny (about two minutes)
    .venv/bin/python bench/neighbour_skin.py --cloud torus --size 2000

Prints, per (size, skin in mean edges): process seconds over all queries, rows rebuilt per row
queried, and the ratio to the k-d tree's time; every answer is checked against the tree's.
"""

from __future__ import annotations

import time

import numpy as np

from sampling import one_cloud  # bench/sampling.py (this script's folder)

from foil_addon.core import FoilSimulation
from foil_addon.core.geometry.neighbour_list import NeighbourList
from foil_addon.core.model.levels import NEIGHBOUR_SKIN

VARIANTS = [(24, 0.5), (24, 1.0), (32, 0.5), (32, 1.0), (32, 2.0), (48, 1.0), (48, 2.0)]


def main(argv=None) -> int:
    args, cloud = one_cloud(__doc__, argv)
    sim = FoilSimulation(cloud["points"])
    spent = {v: 0.0 for v in VARIANTS + ["tree"]}
    rebuilt = {v: 0 for v in VARIANTS}
    queried = [0]
    shadows: dict = {}
    real_query = NeighbourList.query

    def query(lists, x, rows, k, bound):
        answer = real_query(lists, x, rows, k, bound)
        if k == 1:                                   # the attraction's: not what is measured
            return answer
        level = id(lists)
        if level not in shadows:                     # a new level: new lists for every variant
            edge = lists.skin / NEIGHBOUR_SKIN       # the level's mean edge
            shadows.clear()
            shadows[level] = {v: NeighbourList(lists.tree, v[0], v[1] * edge)
                              for v in VARIANTS}
        t = time.process_time()
        want, _ = lists.tree.query(x[rows], k=k, distance_upper_bound=bound)
        spent["tree"] += time.process_time() - t
        queried[0] += len(rows)
        for v, shadow in shadows[level].items():
            before = shadow.builds
            t = time.process_time()
            dist, _ = real_query(shadow, x, rows, k, bound)
            spent[v] += time.process_time() - t
            rebuilt[v] += shadow.builds - before
            np.testing.assert_allclose(np.sort(dist, axis=1), want, rtol=1e-12)
        return answer

    NeighbourList.query = query
    try:
        for _ in sim.steps():
            pass
    finally:
        NeighbourList.query = real_query
    print(f"# {args.cloud} {args.size}: {sim.iteration} iterations, {queried[0]:,} rows queried "
          f"by the support contact; the k-d tree alone: {spent['tree']:.2f} s\n")
    print("| list size | skin (mean edges) | s | rows rebuilt / row queried | time / tree's |")
    print("|---|---|---|---|---|")
    for v in VARIANTS:
        print(f"| {v[0]} | {v[1]:g} | {spent[v]:.2f} | {rebuilt[v] / queried[0]:.3f} | "
              f"{spent[v] / spent['tree']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
