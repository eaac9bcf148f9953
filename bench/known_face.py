"""Would a point's last face decide its next enclosure test? Over one run, every point test of the
guard is also judged from the face the point's previous test found (issue 38, "points that know
their face"), and the verdicts are compared with the guard's full search and, where they differ,
with the exact winding number. Prints counts; changes nothing in the run. From the repository
root (so that the tree's own foil_addon is imported)::

    OMP_NUM_THREADS=1 python -m bench.known_face bunny 2000

The fast path judged here decides a test where the closest feature of the known face, or of the
closest of it and the three faces across its edges, lies inside that face, the point's fan is
ordinary (``NARROW_FAN``), no second sheet is near (``Containment._second_sheet``) and the face is
in the fan of the nearest vertex.
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from bench import cases
from bench.sampling import make_cloud

COUNTS: Counter = Counter()


def _closest_of(x, faces, p, candidates):
    """Closest feature, face and distance of each point over its (q, k) candidate faces."""
    from foil_addon.core.geometry.closest import closest_on_triangles
    from foil_addon.core.geometry.vectors import norms
    best = np.full(len(p), np.inf)
    face = candidates[:, 0].copy()
    feature = np.zeros(len(p), dtype=np.int64)
    closest = np.zeros_like(p)
    for j in range(candidates.shape[1]):
        c, feat, _ = closest_on_triangles(p, *x[faces[candidates[:, j]]].transpose(1, 0, 2))
        d = norms(p - c)
        take = d < best
        best[take], face[take], feature[take], closest[take] = d[take], candidates[take, j], \
            feat[take], c[take]
    return closest, feature, face


def _judge(guard, x, ids, known, found, name, candidates):
    """Count the tests the fast path over ``candidates`` decides, and where it is wrong."""
    from foil_addon.core.geometry import parallel
    from foil_addon.core.geometry.vectors import dot
    from foil_addon.core.geometry.winding import winding_numbers_exact
    from foil_addon.core.guards.containment import SHEET_CANDIDATES
    from foil_addon.core.guards.depths import feature_normals
    topo, around, face_edges, edge_faces = guard.level
    p = guard.points[ids]
    closest, feature, face = _closest_of(x, topo.faces, p, candidates)
    normal = feature_normals(x, topo, around, face_edges, edge_faces, face, feature,
                             topo.faces[face])
    inside = dot(p - closest, normal) <= 0
    gap, near = parallel.step_tree(x).query(p, k=SHEET_CANDIDATES)
    v = near[:, 0]
    rows, _ = guard._second_sheet(v, gap, near, guard._folded_fans(x))
    lone = np.ones(len(p), dtype=bool)
    lone[rows] = False
    decided = ((feature == 0) & lone & ~guard.narrow[v]
               & (around[v] == face[:, None]).any(axis=1))
    wrong = decided & (inside != (found.depth > 0))
    COUNTS[f"{name}: decided"] += int(decided.sum())
    COUNTS[f"{name}: decided, another sign than the full search"] += int(wrong.sum())
    COUNTS[f"{name}: ... of which the full search reads outside"] += int(
        (wrong & (found.depth < 0)).sum())
    if wrong.any():
        truth = winding_numbers_exact(x, topo.faces, p[wrong]) > 0.5
        COUNTS[f"{name}: ... of which the winding number agrees with the full search"] += int(
            (truth == (found.depth[wrong] > 0)).sum())


def install():
    from foil_addon.core.guards import containment, depths
    full_test = containment.Containment._test

    def test(self, x, ids, folded=None):
        if getattr(self, "_known_level", None) is not self.level:
            self._known_level, self._known = self.level, np.full(len(self.points), -1)
        known = self._known[ids]
        found = full_test(self, x, ids, folded)
        have = known >= 0
        COUNTS["point tests"] += len(ids)
        COUNTS["point tests with a known face"] += int(have.sum())
        if have.any():
            sub = depths.Depths(found.depth[have], found.face[have])
            face_edges, edge_faces = self.level[2], self.level[3]
            f = known[have]
            pair = edge_faces[face_edges[f]]                               # (q, 3, 2)
            across = np.where(pair[..., 0] == f[:, None], pair[..., 1], pair[..., 0])
            _judge(self, x, ids[have], f, sub, "known face", f[:, None])
            _judge(self, x, ids[have], f, sub, "known face and the three across its edges",
                   np.concatenate([f[:, None], across], axis=1))
        self._known[ids] = found.face
        return found

    containment.Containment._test = test


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("cloud")
    ap.add_argument("n", type=int)
    ap.add_argument("--noise", type=float, default=0.0)
    args = ap.parse_args(argv)
    spec = next(c for c in cases.CLOUDS if c.name == args.cloud)
    cloud = make_cloud(spec, args.n, args.noise, cases.SEED)
    from foil_addon.core.geometry import parallel
    parallel.QUERY_WORKERS = 1
    install()
    from foil_addon.core.simulation import FoilSimulation
    sim = FoilSimulation(cloud["points"])
    while not sim.done:
        sim.step()
    for key, value in COUNTS.items():
        print(f"{key}: {value}")


if __name__ == "__main__":
    main()
