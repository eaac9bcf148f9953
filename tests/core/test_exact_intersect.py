"""The self-intersection test is exact: touching counts, nothing is shrunk, adjacent faces meet
only beyond what they share. Checked against rational arithmetic (fractions) on pairs built to lie
on the edge: a corner on the other face, on its edge, in its plane, or one float step off."""

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from foil_testkit.threads import recorded_runs
from foil_addon.core.geometry.exact import orient2
from foil_addon.core.geometry import parallel
from foil_addon.core.geometry.intersect import (degenerate_by_sign, intersecting_faces,
                                                pairs_intersect, self_intersections)
from foil_addon.core.geometry.tritri import triangles_intersect

TINY = 5e-324                       # the smallest float64 above zero


def _rational_apart(P, Q) -> bool:
    """Closed triangles P, Q (3, 3) apart, by separating axes in exact rationals: the two
    normals, the nine edge-edge cross products and the six in-plane edge normals (enough for
    coplanar pairs too)."""
    P = [[Fraction(float(c)) for c in p] for p in P]
    Q = [[Fraction(float(c)) for c in q] for q in Q]

    def sub(a, b):
        return [x - y for x, y in zip(a, b)]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    def dot(a, b):
        return sum(x * y for x, y in zip(a, b))

    eP = [sub(P[(k + 1) % 3], P[k]) for k in range(3)]
    eQ = [sub(Q[(k + 1) % 3], Q[k]) for k in range(3)]
    nP, nQ = cross(eP[0], eP[1]), cross(eQ[0], eQ[1])
    axes = [nP, nQ] + [cross(a, b) for a in eP for b in eQ]
    axes += [cross(nP, e) for e in eP] + [cross(nQ, e) for e in eQ]
    for axis in axes:
        p, q = [dot(axis, x) for x in P], [dot(axis, x) for x in Q]
        if max(p) < min(q) or max(q) < min(p):
            return True
    return False


def _edge_cases(n: int, seed: int):
    """Pairs whose answer hangs on the last bit: Q's first corner on P (inside, on an edge, at a
    corner), nudged by one float step or not; some pairs coplanar in z = 0."""
    rng = np.random.default_rng(seed)
    P, Q = rng.random((n, 3, 3)), rng.random((n, 3, 3))
    flat = rng.random(n) < 0.3
    P[flat, :, 2] = Q[flat, :, 2] = 0.0
    w = rng.dirichlet([1, 1, 1], size=n)
    where = rng.integers(0, 3, n)                       # 0 inside, 1 on an edge, 2 a corner
    w[where == 1, 2] = 0.0
    w[where == 2] = [1.0, 0.0, 0.0]
    w /= w.sum(axis=1, keepdims=True)
    Q[:, 0] = np.einsum("nk,nkc->nc", w, P)
    nudge = rng.integers(-1, 2, (n, 3)) * (rng.random((n, 1)) < 0.5)
    Q[:, 0] = np.where(nudge > 0, np.nextafter(Q[:, 0], np.inf),
                       np.where(nudge < 0, np.nextafter(Q[:, 0], -np.inf), Q[:, 0]))
    return P, Q


@pytest.mark.parametrize("seed", [1, 2])
def test_triangle_pairs_on_the_edge_match_rational_arithmetic(seed):
    P, Q = _edge_cases(600, seed)
    got = triangles_intersect(P, Q)
    want = np.array([not _rational_apart(p, q) for p, q in zip(P, Q)])
    assert 0.2 < want.mean() < 0.95                 # both verdicts occur
    assert np.array_equal(got, want)
    assert np.array_equal(got, triangles_intersect(Q[:, [1, 2, 0]], P[:, ::-1]))


def test_exact_2d_orientation_of_nearly_collinear_points():
    rng = np.random.default_rng(4)
    a, b = rng.random((2, 3000, 3))
    c = a + 0.3 * (b - a) + rng.normal(scale=1e-17, size=(3000, 3))
    axis = rng.integers(0, 3, 3000)
    got = np.sign(orient2(a, b, c, axis))
    want = []
    for p, q, r, k in zip(a, b, c, axis):
        i, j = (k + 1) % 3, (k + 2) % 3
        u = [Fraction(float(q[t])) - Fraction(float(p[t])) for t in range(3)]
        v = [Fraction(float(r[t])) - Fraction(float(p[t])) for t in range(3)]
        det = u[i] * v[j] - u[j] * v[i]
        want.append((det > 0) - (det < 0))
    assert len(set(want)) == 3                      # -1, 0 and +1 all occur
    assert np.array_equal(got, want)


def test_non_adjacent_faces_that_touch_intersect():
    base = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    for z, meets in ((0.0, True), (TINY, False), (-TINY, True)):
        # A tent over face 0 whose apex comes down to (or a hair above) the face's interior.
        V = np.array(base + [[0.25, 0.25, z], [2, 2, 1], [-1, 2, 1]])
        assert len(self_intersections(V, [[0, 1, 2], [3, 4, 5]])) == int(meets), z
    # Edge on edge: face 1's edge pierces z = 0 on face 0's edge x + y = 1, or a float step out.
    for x, meets in ((0.5, True), (np.nextafter(0.5, 1.0), False)):
        V = np.array(base + [[x, 0.5, 1], [x, 0.5, -1], [3, 3, 0]])
        assert len(self_intersections(V, [[0, 1, 2], [3, 4, 5]])) == int(meets), x
    # A corner of one face on a corner of another (distinct vertices, same position).
    V = np.array(base + [[1, 0, 0], [2, 0, 1], [2, 1, 0]])
    assert len(self_intersections(V, [[0, 1, 2], [3, 4, 5]])) == 1


def test_touch_found_far_from_the_origin():
    """Boxes that only touch, at coordinates whose box centres round: the broad phase finds them."""
    base = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]) * 0.3 + 1e7 + 0.1
    other = base + [0.3, 0.0, 0.0]                  # its first corner is base's second
    other[0] = base[1]
    V = np.vstack([base, other])
    assert len(self_intersections(V, [[0, 1, 2], [3, 4, 5]])) == 1
    V[3] = np.nextafter(V[3], np.inf)
    assert len(self_intersections(V, [[0, 1, 2], [3, 4, 5]])) == 0


def test_faces_sharing_a_vertex_meet_only_beyond_it():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],
                  [0.5, 0.5, 0.0], [0.5, 0.5, 1.0],        # face 1 lies along face 0's edge 1-2
                  [0.5, 0.5, TINY],                         # ... or a hair above it
                  [2, 0, 0], [0, -1, 0], [2, -TINY, 0]])
    assert len(self_intersections(V, [[0, 1, 2], [0, 3, 4]])) == 1
    assert len(self_intersections(V, [[0, 1, 2], [0, 5, 4]])) == 0
    # Coplanar sectors sharing a ray from the vertex meet along it; a hair apart they do not.
    assert len(self_intersections(V, [[0, 1, 2], [0, 7, 6]])) == 1
    assert len(self_intersections(V, [[0, 1, 2], [0, 7, 8]])) == 0


def test_faces_sharing_an_edge_meet_only_when_folded_flat():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.25, 0.5, 0], [0.25, 0.5, TINY],
                  [0.5, -1, 0], [0.25, 0.5, -TINY]])
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 3]])) == 1     # flat onto itself
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 4]])) == 0     # the least dihedral
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 6]])) == 0
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 5]])) == 0     # flat, opposite sides


def test_collinear_faces_are_degenerate_not_tested():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0.5, -1, 0], [0.5, 1, 1]])
    F = np.array([[0, 1, 2], [3, 4, 5], [0, 0, 3]])
    assert degenerate_by_sign(V, F).tolist() == [True, False, True]
    assert len(self_intersections(V, F)) == 0


def test_noisy_bunny_crossing_is_found():
    """The shared case (issue 40): a vertex about 3e-9 beyond a face across the surface, in a
    patch of the 20k noisy bunny's foil. Blender's BVHTree.overlap, pymeshlab and rationals
    report these 6 faces; the test that shrank triangles first reported none."""
    data = np.load(Path(__file__).parent / "data" / "noisy_bunny_crossing_patch.npz")
    hit = data["face_ids"][intersecting_faces(data["vertices"], data["faces"])]
    assert hit.tolist() == sorted(data["crossing_faces"].tolist())


def test_verdicts_in_slices_on_threads(monkeypatch):
    """A large batch of pairs is judged in slices, one per thread, with the verdicts of one pass:
    faces on few vertices, so that the pairs share none, one or two of them."""
    rng = np.random.default_rng(3)
    V = rng.random((40, 3))
    F = np.array([rng.choice(40, 3, replace=False) for _ in range(300)])
    pairs = rng.integers(0, len(F), (5000, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    shared = (F[pairs[:, 0]][:, :, None] == F[pairs[:, 1]][:, None, :]).any(axis=2).sum(axis=1)
    assert set(shared.tolist()) >= {0, 1, 2}
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 1)
    one = pairs_intersect(V, F, pairs)
    assert 0.05 < one.mean() < 0.95
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 3)
    monkeypatch.setattr(parallel, "BATCH_FROM", 1000)
    slices = recorded_runs(monkeypatch)
    assert np.array_equal(pairs_intersect(V, F, pairs), one)
    assert slices == [3]
