"""The crossing guard: a step may not push one sheet of the foil through another."""

import numpy as np

from foil_addon.core.geometry.mesh import vertex_faces
from foil_addon.core.guards.crossings import close_face_pairs, crossing_guard
from foil_addon.core.geometry.intersect import self_intersections
from foil_addon.core.geometry.mesh import Topology, edge_lengths


def _sheet(n, h, z, shift=0.0, first=0):
    """An n x n grid of spacing h at height z, two triangles per cell; vertex ids from ``first``."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = np.stack([i.ravel() * h + shift, j.ravel() * h + shift, np.full(n * n, z)], axis=1)
    v = lambda a, b: first + a * n + b
    a, b = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a, b = a.ravel(), b.ravel()
    faces = np.concatenate([np.stack([v(a, b), v(a + 1, b), v(a + 1, b + 1)], 1),
                            np.stack([v(a, b), v(a + 1, b + 1), v(a, b + 1)], 1)])
    return x, faces


def _two_sheets(gap, h=1.0, n=6):
    xa, fa = _sheet(n, h, 0.0)
    xb, fb = _sheet(n, h, gap, shift=0.3 * h, first=n * n)
    x = np.vstack([xa, xb])
    topo = Topology.from_faces(np.vstack([fa, fb]), len(x))
    return x, topo, n * n


def _dent(x, first_b, depth, h=1.0, n=6):
    """Move the upper sheet's middle vertices down by ``depth`` (its rim stays)."""
    centre = np.array([(n - 1) * h / 2 + 0.3 * h] * 2)
    middle = np.zeros(len(x), dtype=bool)
    middle[first_b:] = np.linalg.norm(x[first_b:, :2] - centre, axis=1) < 1.6 * h
    x[middle, 2] -= depth
    return middle


def test_a_sheet_dented_through_another_is_put_back():
    x_old, topo, first_b = _two_sheets(0.1)
    x = x_old.copy()
    middle = _dent(x, first_b, 0.25)                       # a quarter edge: through the lower sheet
    assert len(self_intersections(x, topo.faces)) > 0
    reverted = crossing_guard(x_old, x, topo, vertex_faces(topo),
                              float(edge_lengths(x, topo.edges).mean()))
    assert len(self_intersections(x, topo.faces)) == 0
    assert reverted.any()
    assert np.array_equal(x[reverted], x_old[reverted])
    assert np.array_equal(x[~reverted], x_old[~reverted] - [0, 0, 0.25] * middle[~reverted, None])


def test_a_step_that_keeps_the_sheets_apart_is_left_alone():
    x_old, topo, first_b = _two_sheets(0.6)
    x = x_old.copy()
    _dent(x, first_b, 0.5)                                 # closer, but still above
    before = x.copy()
    reverted = crossing_guard(x_old, x, topo, vertex_faces(topo),
                              float(edge_lengths(x, topo.edges).mean()))
    assert not reverted.any()
    assert np.array_equal(x, before)


def test_a_lone_sheet_has_no_close_face_pairs():
    """Only vertices that share no edge count: a flat sheet is never close to itself."""
    x, faces = _sheet(8, 1.0, 0.0)
    topo = Topology.from_faces(faces, len(x))
    mean_edge = float(edge_lengths(x, topo.edges).mean())
    assert len(close_face_pairs(x, topo, vertex_faces(topo), mean_edge)) == 0
