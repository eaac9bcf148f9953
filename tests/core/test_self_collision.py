"""Self-collision: facing sheets are pushed apart along their normals, one crowded sheet within it."""

import numpy as np

from foil_addon.core.constraints.contact import self_collision
from foil_addon.core.geometry.mesh import Topology

GAP = 0.75


def _pair(a, b, normal_a, normal_b, connected=False):
    """Vertices 0 and 1 at ``a`` and ``b``; the rest of the mesh far away (beyond the gap)."""
    x = np.array([a, b, [10, 0, 0], [10, 1, 0], [-10, 0, 0], [-10, 1, 0]], dtype=float)
    faces = [[0, 1, 2]] if connected else [[0, 2, 3], [1, 4, 5]]
    normals = np.zeros_like(x)
    normals[0], normals[1] = normal_a, normal_b
    return x, normals, Topology.from_faces(np.array(faces), len(x))


def test_facing_sheets_move_out_along_their_normals_by_half_the_overlap():
    # Two sheets closing in from the inside: each vertex lies behind the other's tangent plane.
    x, n, topo = _pair([0, 0, 0], [0, 0, 0.25], [0, 0, -1], [0, 0, 1])
    shift = self_collision(x, n, np.ones(len(x), bool), topo, GAP)
    np.testing.assert_allclose(shift[0], [0, 0, -0.25])
    np.testing.assert_allclose(shift[1], [0, 0, 0.25])
    assert not shift[2:].any()


def test_a_fixed_vertex_stays_and_its_partner_takes_the_whole_overlap():
    x, n, topo = _pair([0, 0, 0], [0, 0, 0.25], [0, 0, -1], [0, 0, 1])
    free = np.ones(len(x), bool)
    free[0] = False
    shift = self_collision(x, n, free, topo, GAP)
    np.testing.assert_allclose(shift[0], 0.0)
    np.testing.assert_allclose(shift[1], [0, 0, 0.5])


def test_crowded_vertices_of_one_sheet_move_apart_within_it():
    # Two close vertices on a convex sheet (normals tilted away from each other, as on a sphere):
    # they pass the behind test, but lifting them off the surface is not what separates them.
    tilt = 0.2
    x, n, topo = _pair([0, 0, 0], [0.25, 0, 0], [-tilt, 0, 1], [tilt, 0, 1])
    n[:2] /= np.linalg.norm(n[:2], axis=1, keepdims=True)
    shift = self_collision(x, n, np.ones(len(x), bool), topo, GAP)
    assert shift[0, 0] < 0 < shift[1, 0]                       # apart along the line between them
    np.testing.assert_allclose(np.einsum("ij,ij->i", shift[:2], n[:2]), 0.0, atol=1e-12)
    after = np.linalg.norm((x[1] + shift[1]) - (x[0] + shift[0]))
    assert after > 0.25 + 0.4       # most of the 0.5 overlap is made up in one step


def test_outsides_facing_and_adjacent_pairs_are_left_alone():
    # The two walls of a dent face each other with their outsides: pressure separates them.
    x, n, topo = _pair([0, 0, 0], [0, 0, 0.25], [0, 0, 1], [0, 0, -1])
    assert not self_collision(x, n, np.ones(len(x), bool), topo, GAP).any()
    # Ends of one edge are never a collision, however close.
    x, n, topo = _pair([0, 0, 0], [0, 0, 0.25], [0, 0, -1], [0, 0, 1], connected=True)
    assert not self_collision(x, n, np.ones(len(x), bool), topo, GAP).any()
