"""Mesh validation: topology, exact self-intersection, winding numbers, distances, sampling."""

import numpy as np
import pytest

from foil_testkit import clouds
from foil_testkit.threads import threads_calling
from foil_addon.core.geometry.distance import point_triangle_sq
from foil_addon.core.geometry.quality import (bbox_diagonal, chamfer_hausdorff, degenerate_faces,
                                     edge_topology, enclosure, has_self_intersection,
                                     intersecting_faces, point_mesh_distance, sample_surface,
                                     self_intersections, smallest_angle, triangle_min_angles,
                                     winding_numbers,
                                     winding_numbers_exact)
from foil_testkit.testshapes import dented_box, icosphere, signed_volume, torus_mesh
from foil_addon.core.geometry.tritri import segment_triangle, triangles_intersect

TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def two_tets(offset):
    return np.vstack([TET_V, TET_V + offset]), np.vstack([TET_F, TET_F + 4])


def sat_reference(P, Q):
    """Independent test for triangles in general position: 11 separating axes."""
    eP, eQ = P[:, [1, 2, 0]] - P, Q[:, [1, 2, 0]] - Q
    axes = [np.cross(eP[:, 0], eP[:, 1]), np.cross(eQ[:, 0], eQ[:, 1])]
    axes += [np.cross(eP[:, i], eQ[:, j]) for i in range(3) for j in range(3)]
    separated = np.zeros(len(P), dtype=bool)
    for a in axes:
        p, q = np.einsum("nkc,nc->nk", P, a), np.einsum("nkc,nc->nk", Q, a)
        separated |= (p.max(1) < q.min(1)) | (q.max(1) < p.min(1))
    return ~separated


def planar_reference(P, Q):
    """Coplanar triangles in z = 0: 2D separating axes (edge normals of both)."""
    P2, Q2 = P[..., :2], Q[..., :2]
    separated = np.zeros(len(P), dtype=bool)
    for T in (P2, Q2):
        e = T[:, [1, 2, 0]] - T
        for k in range(3):
            a = np.stack([-e[:, k, 1], e[:, k, 0]], axis=1)
            p, q = np.einsum("nkc,nc->nk", P2, a), np.einsum("nkc,nc->nk", Q2, a)
            separated |= (p.max(1) < q.min(1)) | (q.max(1) < p.min(1))
    return ~separated


# -- topology ---------------------------------------------------------------------------------

def test_icosphere_is_closed_manifold_genus_0():
    V, F = icosphere(3)
    t = edge_topology(F)
    assert t.valid_closed_manifold and t.genus == 0 and t.euler == 2 and t.components == 1
    assert t.n_edges == 3 * len(F) // 2 and t.n_vertices == len(V)


def test_torus_genus_1_and_two_tori_genus_2():
    V, F = torus_mesh(1.0, 0.3, 24, 12)
    assert edge_topology(F).genus == 1
    t2 = edge_topology(np.vstack([F, F + len(V)]))
    assert t2.components == 2 and t2.genus == 2 and t2.valid_closed_manifold


def test_open_mesh_is_not_closed():
    _, F = icosphere(1)
    t = edge_topology(F[1:])
    assert not t.closed and t.boundary_edges == 3 and t.edge_manifold and t.vertex_manifold
    assert t.genus is None and not t.valid_closed_manifold


def test_bowtie_vertex_detected():
    V = np.vstack([TET_V, TET_V[1:] * -1])  # second tetrahedron shares vertex 0 only
    F = np.vstack([TET_F, np.where(TET_F == 0, 0, TET_F + 3)[:, ::-1]])
    t = edge_topology(F)
    assert t.closed and t.edge_manifold and t.oriented
    assert not t.vertex_manifold and t.nonmanifold_vertices == 1 and not t.valid_closed_manifold
    assert signed_volume(V, F) > 0


def test_edge_with_three_faces_detected():
    V, F = icosphere(1)
    a, b = F[0, 0], F[0, 1]
    F3 = np.vstack([F, [[a, b, len(V)]]])
    t = edge_topology(F3)
    assert not t.edge_manifold and t.nonmanifold_edges == 1 and not t.closed
    assert not t.valid_closed_manifold


def test_flipped_face_detected():
    _, F = icosphere(1)
    F = F.copy()
    F[5] = F[5, ::-1]
    t = edge_topology(F)
    assert t.closed and t.vertex_manifold and not t.oriented and not t.valid_closed_manifold


def test_degenerate_and_min_angles():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0], [0, 1, 0], [2, 0, 0]])
    F = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4], [0, 0, 1]])
    ang = triangle_min_angles(V, F)
    assert ang[0] == pytest.approx(60) and ang[1] == pytest.approx(45) and ang[2] == 0
    assert degenerate_faces(V, F).tolist() == [False, False, True, True]
    assert edge_topology(F).degenerate_faces == 1


def test_smallest_angle_of_a_mesh():
    """The frame statistic (one angle per face) is the least of every face's three angles."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        V = rng.normal(size=(12, 3)) * rng.uniform(0.01, 100.0)
        F = np.array([rng.permutation(12)[:3] for _ in range(15)])
        assert smallest_angle(V, F) == pytest.approx(triangle_min_angles(V, F).min(), abs=1e-9)
    V, F = icosphere(2)
    assert smallest_angle(V, F) == pytest.approx(triangle_min_angles(V, F).min(), abs=1e-9)
    assert smallest_angle(V, F) > 50
    flat = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=float)
    assert smallest_angle(flat, [[0, 1, 3]]) == pytest.approx(45)
    assert smallest_angle(flat, [[0, 1, 3], [0, 1, 2]]) == 0      # collinear corners
    assert smallest_angle(flat, [[0, 1, 3], [0, 0, 1]]) == 0      # a repeated corner


# -- self-intersection ------------------------------------------------------------------------

def test_interpenetrating_tetrahedra_intersect():
    V, F = two_tets(0.3)
    pairs = self_intersections(V, F)
    assert len(pairs) > 0 and has_self_intersection(V, F)
    assert np.all(pairs[:, 0] < 4) and np.all(pairs[:, 1] >= 4)  # only across the two solids
    V, F = two_tets(1.5)
    assert len(self_intersections(V, F)) == 0 and not has_self_intersection(V, F)


def test_clean_meshes_have_no_self_intersection():
    prism = clouds.l_prism(10)
    for V, F in (icosphere(4), torus_mesh(1.0, 0.3, 48, 16), dented_box(),
                 (prism.true_vertices, prism.true_faces)):
        assert len(self_intersections(V, F)) == 0


def test_vertex_pushed_through_the_far_side_is_a_fold():
    V, F = icosphere(3)
    V = V.copy()
    V[0] = -1.5 * V[0]  # spikes from its ring cross the opposite side of the sphere
    pairs = self_intersections(V, F)
    assert len(pairs) > 0
    around = np.flatnonzero((F == 0).any(axis=1))
    assert np.isin(pairs, around).any(axis=1).all()  # every pair involves a moved face
    assert intersecting_faces(V, F).sum() == len(np.unique(pairs))
    V[0] = -0.5 * V[0] / 1.5  # inside but not through: still embedded
    assert len(self_intersections(V, F)) == 0


def test_shared_edge_only_flat_fold_counts():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0.5, 0], [0.5, 1, 1e-9]])
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 3]])) == 0  # flat, opposite sides
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 4]])) == 1  # folded flat onto itself
    assert len(self_intersections(V, [[0, 1, 2], [1, 0, 5]])) == 0  # a tiny dihedral is fine
    assert len(self_intersections(V, [[0, 1, 2], [0, 1, 2]])) == 1  # duplicated face


def test_shared_vertex_pairs():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],  # face 0 in z = 0
                  [0.2, 0.2, -1], [0.2, 0.2, 1],    # face 1 pierces face 0
                  [-1, 0, 0.5], [0, -1, 0.5]])      # face 2 only touches at vertex 0
    assert self_intersections(V, [[0, 1, 2], [0, 3, 4]]).tolist() == [[0, 1]]
    assert len(self_intersections(V, [[0, 1, 2], [0, 5, 6]])) == 0
    # Coplanar, sharing a vertex: overlapping sectors intersect, disjoint ones do not.
    W = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [-1, 0, 0], [0, -1, 0]])
    assert len(self_intersections(W, [[0, 1, 2], [0, 1, 3]])) == 1  # shares an edge, overlaps
    assert len(self_intersections(W, [[0, 1, 3], [0, 3, 2], [0, 2, 4]])) == 0
    assert len(self_intersections(W, [[0, 3, 2], [0, 4, 5]])) == 0


def test_triangle_test_matches_separating_axes_on_random_pairs():
    rng = np.random.default_rng(7)
    P, Q = rng.random((30000, 3, 3)), rng.random((30000, 3, 3))
    got = triangles_intersect(P, Q)
    assert 0.1 < got.mean() < 0.9
    assert np.array_equal(got, sat_reference(P, Q))
    # Symmetric and invariant under vertex order.
    assert np.array_equal(got, triangles_intersect(Q[:, [2, 0, 1]], P[:, ::-1]))


def test_coplanar_random_pairs_match_2d_reference():
    rng = np.random.default_rng(3)
    P, Q = rng.random((5000, 3, 3)), rng.random((5000, 3, 3))
    P[..., 2] = Q[..., 2] = 0.0
    got = triangles_intersect(P, Q)
    assert 0.1 < got.mean() < 0.9
    assert np.array_equal(got, planar_reference(P, Q))


def test_segment_triangle():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]] * 4, dtype=float)
    a = np.array([[0.2, 0.2, -1], [2, 2, -1], [0.2, 0.2, 0], [-1, 0.5, 0]], dtype=float)
    b = np.array([[0.2, 0.2, 1], [2, 2, 1], [0.3, 0.3, 0], [-0.5, 0.5, 0]], dtype=float)
    assert segment_triangle(a, b, tri).tolist() == [True, False, True, False]


# -- winding numbers --------------------------------------------------------------------------

def test_winding_inside_outside_sphere():
    V, F = icosphere(3)
    Q = np.array([[0, 0, 0], [0.5, 0.2, -0.1], [0, 0, 0.95], [2, 0, 0], [0, 1.05, 0]])
    w = winding_numbers_exact(V, F, Q)
    assert np.allclose(w, [1, 1, 1, 0, 0], atol=1e-9)
    assert np.allclose(winding_numbers_exact(V, F[:, ::-1], Q), -w)  # inward orientation


def test_open_hemisphere_winds_one_half_at_its_centre():
    V, F = icosphere(3)
    F = F[(V[F][:, :, 2] >= -1e-12).all(axis=1)]
    assert winding_numbers_exact(V, F, [[0, 0, 0]])[0] == pytest.approx(0.5, abs=0.02)


def test_hybrid_winding_matches_exact():
    V, F = torus_mesh(1.0, 0.35, 120, 40)
    rng = np.random.default_rng(0)
    Q = rng.uniform([-1.5, -1.5, -0.5], [1.5, 1.5, 0.5], (3000, 3))
    exact = winding_numbers_exact(V, F, Q[:300])
    fast = winding_numbers(V, F, Q, exact=False)
    assert np.abs(fast[:300] - exact).max() < 5e-3
    inside = np.hypot(np.hypot(Q[:, 0], Q[:, 1]) - 1.0, Q[:, 2]) < 0.35
    truly = np.abs(np.hypot(np.hypot(Q[:, 0], Q[:, 1]) - 1.0, Q[:, 2]) - 0.35) > 0.01
    assert np.array_equal((fast >= 0.5)[truly], inside[truly])


# -- distances and sampling -------------------------------------------------------------------

def test_distance_to_square_is_analytic():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    rng = np.random.default_rng(1)
    Q = rng.uniform(-1, 2, (2000, 3))
    dx = np.maximum(0, np.maximum(-Q[:, 0], Q[:, 0] - 1))
    dy = np.maximum(0, np.maximum(-Q[:, 1], Q[:, 1] - 1))
    expect = np.sqrt(dx ** 2 + dy ** 2 + Q[:, 2] ** 2)
    assert np.allclose(point_mesh_distance(V, F, Q), expect, atol=1e-12)


def _brute_distances(V, F, Q):
    """Distance from each query to every face, the smallest: the reference for the fast search."""
    T = V[F]
    return np.sqrt(np.array([point_triangle_sq(np.repeat(q[None], len(F), 0), T[:, 0], T[:, 1],
                                               T[:, 2]).min() for q in Q]))


def test_distance_to_sphere_and_brute_force_with_mixed_face_sizes():
    V, F = icosphere(4)
    rng = np.random.default_rng(2)
    Q = rng.normal(size=(3000, 3)) * 0.8
    d, face = point_mesh_distance(V, F, Q, return_face=True)
    sagitta = 1 - np.cos(np.radians(3.0))  # a level-4 icosphere lies this close to the sphere
    assert np.abs(d - np.abs(np.linalg.norm(Q, axis=1) - 1)).max() < sagitta
    # One huge face far off: the size classes must still find the true nearest face.
    V2 = np.vstack([V, [[3, -20, -20], [3, 20, -20], [3, 0, 30]]])
    F2 = np.vstack([F, [[len(V), len(V) + 1, len(V) + 2]]])
    got = point_mesh_distance(V2, F2, Q[:200])
    assert np.allclose(got, _brute_distances(V2, F2, Q[:200]), rtol=0, atol=1e-12)
    assert face.min() >= 0


def test_distance_to_a_convex_hull_far_from_the_origin_matches_brute_force():
    # A hull's faces are few and of very mixed sizes, and points deep inside it lie far from all of
    # them: the bounds that skip faces (centroid ball, face plane) must skip no nearest face, and a
    # query on a vertex must get exactly 0 even where rounding makes the bounds a hair too tight.
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(4)
    cloud = rng.normal(size=(400, 3)) * [3.0, 1.0, 0.3] + 1e3
    hull = ConvexHull(cloud)
    V, F = cloud, hull.simplices
    Q = np.vstack([rng.normal(size=(600, 3)) * [4.0, 1.5, 0.5] + 1e3, V[hull.vertices]])
    got, face = point_mesh_distance(V, F, Q, return_face=True)
    assert np.allclose(got, _brute_distances(V, F, Q), rtol=0, atol=1e-9)
    assert np.all(got[600:] == 0.0)
    T = V[F]
    nearest = np.sqrt(point_triangle_sq(Q, T[face, 0], T[face, 1], T[face, 2]))
    assert np.array_equal(nearest, got)


def test_distance_is_exactly_zero_on_a_vertex_next_to_a_nearly_touching_face():
    # The query is a corner of one face and lies 1e-18 above a larger face: the bounds that skip
    # faces must allow for their own rounding, or the touching face is skipped and 1e-18 returned.
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = np.array([0.3, 0.3, 1e-18]) + np.r_[rng.random(2) * 0.1, 0.0]
        V = np.array([[-1, -1, 0], [2, -1, 0], [-1, 2, 0], rng.normal(size=3), q, rng.normal(size=3)])
        assert point_mesh_distance(V, np.array([[0, 1, 2], [3, 4, 5]]), q[None])[0] == 0.0


def test_distance_is_found_on_slivers_and_far_from_a_large_face_s_corners():
    # The bounds that skip faces must allow for the rounding of the face itself: the plane of a
    # sliver is off by about eps / sin of its sharp angle, and a query near the origin on a face
    # whose corners lie far from it rounds like the corners, not like the query.
    rng = np.random.default_rng(3)
    far = np.array([[0, 1, 2], [3, 4, 5]])
    for height in (1e-5, 1e-6, 1e-7, 1e-9, 0.0):
        for _ in range(40):
            a, e = rng.normal(size=3), rng.normal(size=3)
            c = a + 0.37 * e + height * np.cross(e, rng.normal(size=3))
            V = np.vstack([a, a + e, c, rng.normal(size=(3, 3)) + 5])
            assert point_mesh_distance(V, far, np.vstack([a + e, a + 0.8 * e])).max() < 1e-9
    for _ in range(200):
        turn = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        V = np.array([[-1, -1, 0], [2, -0.5, 0], [-0.3, 2, 0.0], [2, 2, 0.3]]) @ turn.T
        q = (np.r_[rng.random(2) * 1e-6, 0.0]) @ turn.T
        assert point_mesh_distance(V, np.array([[0, 1, 2], [1, 3, 2]]), q[None])[0] < 1e-12
    corner_at_origin = np.array([[0.1, 0.7, 0.3], [0.0, 0.0, 0.0], [0.9, 0.2, 0.5]])
    d, face = point_mesh_distance(corner_at_origin, np.array([[0, 1, 2]]), np.zeros((1, 3)), True)
    assert d[0] == 0.0 and face[0] == 0


def test_sample_surface_is_area_uniform_and_on_surface():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [3, 0, 0], [3, 3, 0], [0, 3, 5]], dtype=float)
    F = np.array([[0, 1, 2], [3, 4, 5]])
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    P = sample_surface(V, F, 20000, np.random.default_rng(5))
    share = np.mean(P[:, 2] == 0)  # face 1 rises off z = 0 everywhere but on an edge
    p = area[0] / area.sum()
    assert abs(share - p) < 5 * np.sqrt(p * (1 - p) / len(P))
    assert point_mesh_distance(V, F, P).max() < 1e-12
    assert np.array_equal(P, sample_surface(V, F, 20000, 5))  # seed reproducible


def test_chamfer_hausdorff_of_concentric_spheres():
    V, F = icosphere(3)
    same = chamfer_hausdorff(V, F, V, F, n=3000)
    assert same.chamfer < 1e-12 and same.hausdorff < 1e-12
    c, h = chamfer_hausdorff(V, F, 1.1 * V, F, n=3000)
    assert 0.09 < c < 0.1 + 1e-9 and 0.095 < h < 0.1 + 1e-9


def test_bbox_diagonal_and_enclosure():
    assert bbox_diagonal(np.array([[0, 0, 0], [1, 2, 2]])) == pytest.approx(3.0)
    V, F = icosphere(3)
    rng = np.random.default_rng(4)
    P = rng.normal(size=(4000, 3))
    r = np.linalg.norm(P, axis=1)
    mask = enclosure(V, F, P, surface_tol=0.05)
    clear = np.abs(r - 1) > 0.06
    assert np.array_equal(mask[clear], (r < 1)[clear])
    assert mask[np.abs(r - 1) < 0.04].all()  # within the tolerance either side


# -- real models (../shared/models) -----------------------------------------------------------

def _model(name):
    if not clouds.model_path(name).is_file():
        pytest.skip(f"{clouds.model_path(name)} absent: the shared test models are not here")
    from foil_addon.core.fileio.pointio import read_mesh
    return clouds.merge_coincident(*read_mesh(clouds.model_path(name)))


def test_spot_is_clean_and_suzanne_is_messy():
    V, F = _model("spot")
    t = edge_topology(F)
    assert t.valid_closed_manifold and t.genus == 0
    assert not has_self_intersection(V, F)
    V, F = _model("suzanne")
    t = edge_topology(F)
    assert not t.closed and not t.edge_manifold
    assert intersecting_faces(V, F).sum() > 50


def test_chunked_broad_phase_finds_the_same_pairs(monkeypatch):
    from foil_addon.core.geometry import intersect
    V, F = icosphere(3)
    V = V.copy()
    V[[0, 5, 9]] *= -1.4  # three spikes through the far side
    V = np.vstack([V, [[-3, -3, 0.01], [3, -3, 0.01], [0, 4, 0.01]]])  # one big face across
    F = np.vstack([F, [[len(V) - 3, len(V) - 2, len(V) - 1]]])
    whole = self_intersections(V, F)
    monkeypatch.setattr(intersect, "_BROAD_CAP", 500)
    assert np.array_equal(self_intersections(V, F), whole)
    assert len(whole) > 20 and np.isin(len(F) - 1, whole)
    monkeypatch.setattr(intersect, "_CHUNK", 7)          # exact tests in batches of 7 pairs
    assert np.array_equal(self_intersections(V, F), whole)


def test_box_overlap_axis_by_axis_is_the_whole_rows_answer(monkeypatch):
    """Closed boxes: touching counts. Pairs in several bounded pieces, each axis on what the
    axes before left, give the answer of comparing whole rows."""
    from foil_addon.core.geometry import intersect
    rng = np.random.default_rng(4)
    lo = rng.integers(0, 4, (300, 3)).astype(float)       # integer corners: many touch exactly
    hi = lo + rng.integers(0, 3, (300, 3))
    i, j = rng.integers(0, 300, (2, 5000))
    want = ((lo[i] <= hi[j]) & (lo[j] <= hi[i])).all(axis=1)
    touching = ((lo[i] == hi[j]) | (lo[j] == hi[i])).any(axis=1) & want
    assert 0.1 < want.mean() < 0.9 and touching.any()
    monkeypatch.setattr(intersect, "_CHUNK", 300)          # pieces of 1,200 pairs
    assert np.array_equal(intersect._boxes_overlap(lo, hi, i, j), want)


def test_faces_share_a_corner_as_their_sets_say(monkeypatch):
    from foil_addon.core.geometry import intersect
    rng = np.random.default_rng(6)
    F = np.array([rng.choice(30, 3, replace=False) for _ in range(200)])
    i, j = rng.integers(0, 200, (2, 3000))
    want = np.array([bool(set(F[a]) & set(F[b])) for a, b in zip(i, j)])
    assert 0.1 < want.mean() < 0.9
    monkeypatch.setattr(intersect, "_CHUNK", 100)          # pieces of 400 pairs
    assert np.array_equal(intersect._shares_corner(F, i, j), want)


def test_broad_phase_searches_on_threads_yield_the_same_chunks(monkeypatch):
    """The box searches of a large mesh run one per thread at a time: the same chunks, in the
    same order, as one after the other."""
    from foil_addon.core.geometry import intersect, parallel
    V, F = icosphere(3)
    V = V * np.random.default_rng(2).uniform(0.5, 1.5, (len(V), 1))    # boxes of many sizes
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 1)
    one = list(intersect.candidate_chunks(V, F))
    assert len(one) >= 3 and sum(len(c) for c in one) > len(F)
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 3)
    monkeypatch.setattr(parallel, "BATCH_FROM", 100)
    threads = threads_calling(monkeypatch, intersect, "_overlapping")
    three = list(intersect.candidate_chunks(V, F))
    assert any(name.startswith("foil-batch") for name in threads)
    assert len(three) == len(one) and all(np.array_equal(a, b) for a, b in zip(three, one))


def test_candidate_chunks_are_tested_in_even_batches():
    from foil_addon.core.geometry.intersect import _batches
    rng = np.random.default_rng(8)
    for _ in range(100):
        chunks = [rng.integers(0, 99, (int(rng.integers(0, 30)), 2))
                  for _ in range(int(rng.integers(0, 8)))]
        size = int(rng.integers(1, 20))
        out = list(_batches(iter(chunks), size))
        every = np.concatenate(chunks) if chunks else np.zeros((0, 2), dtype=np.int64)
        got = np.concatenate(out) if out else np.zeros((0, 2), dtype=np.int64)
        assert np.array_equal(got, every)                # all of them, in order
        assert all(len(b) == size for b in out[:-1]) and all(len(b) > 0 for b in out)


def test_frame_tests_walk_a_crowded_frame_in_bounded_pieces(monkeypatch):
    """In a coarse frame every face of a fine mesh sits on a few spots, so the box search finds
    pairs by the hundred thousand: it hands them over in pieces of about _BROAD_CAP, the same
    pairs in all, and the verdicts do not change."""
    from foil_addon.core.geometry import intersect
    V, F = icosphere(3)
    rng = np.random.default_rng(1)
    spots = np.array([[0, 0, 5], [0.1, 0, 5], [0, 0.1, 5]])
    top = V[:, 2] > 0.3                          # the top drawn onto three spots far above
    crumpled = V.copy()
    crumpled[top] = spots[rng.integers(0, 3, top.sum())] + rng.normal(0, 1e-3, (top.sum(), 3))
    faces = np.arange(0, len(F), 3)
    lo, hi = intersect.face_boxes(crumpled, F)

    def found(pieces):
        return {(int(r), int(o)) for rows, others in pieces for r, o in zip(rows, others)}

    whole = list(intersect._box_candidates(lo, hi, F, faces, True))
    frames = [V, crumpled, V * 1.01]
    verdicts = intersect.crossing_faces_in_frames(frames, F, faces, apart=True)
    monkeypatch.setattr(intersect, "_BROAD_CAP", 5_000)
    pieces = list(intersect._box_candidates(lo, hi, F, faces, True))
    assert len(whole) == 1 and len(whole[0][0]) > 40_000
    assert len(pieces) > 5 and max(len(rows) for rows, _ in pieces) <= 2 * 5_000
    assert found(pieces) == found(whole)
    assert verdicts.any() and not verdicts.all()
    assert np.array_equal(intersect.crossing_faces_in_frames(frames, F, faces, apart=True),
                          verdicts)


def test_crossing_faces_in_frames_is_every_frame_tested_alone(monkeypatch):
    """The windowed search (boxes swept over several frames) finds what testing each frame on
    its own finds: the faces that cross in at least one frame, and no others."""
    from foil_addon.core.geometry.intersect import crossing_faces, crossing_faces_in_frames
    V, F = icosphere(3)
    rng = np.random.default_rng(3)
    frames = [V * (1 + 0.05 * k) for k in range(7)]
    for k, spike in ((2, 0), (5, 40)):           # one vertex through the far side, in two frames
        frames[k] = frames[k].copy()
        frames[k][spike] *= -1.5
    frames[6] = frames[6] + rng.normal(0, 0.02, V.shape)
    faces = rng.choice(len(F), 120, replace=False)
    alone = np.zeros(len(faces), dtype=bool)
    for frame in frames:
        alone |= crossing_faces(frame, F, faces)
    assert alone.any() and not alone.all()
    for window in (1, 3, 8):
        assert np.array_equal(crossing_faces_in_frames(frames, F, faces, window=window), alone)
    # two or three windows at once, one a thread
    from foil_addon.core.geometry import intersect, parallel
    threads = threads_calling(monkeypatch, intersect, "_window_hits")
    for count in (2, 3):
        monkeypatch.setattr(parallel, "QUERY_WORKERS", count)
        for window in (1, 3):
            assert np.array_equal(crossing_faces_in_frames(frames, F, faces, window=window), alone)
    assert any(name.startswith("foil-batch") for name in threads)
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 1)
    assert np.array_equal(crossing_faces(frames[2], F, np.arange(len(F))),
                          intersecting_faces(frames[2], F))
    # against some faces only: what testing every pair with them finds
    from foil_addon.core.geometry.intersect import pairs_intersect
    others = rng.choice(len(F), 300, replace=False)
    pairs = np.array([(f, g) for f in faces for g in others if f != g])
    brute = np.zeros(len(F), dtype=bool)
    brute[pairs[pairs_intersect(frames[2], F, pairs), 0]] = True
    restricted = crossing_faces(frames[2], F, faces, others=others)
    assert np.array_equal(restricted, brute[faces])
    assert 0 < restricted.sum() < crossing_faces(frames[2], F, faces).sum()


def test_crumpled_mesh_early_out():
    _, F = icosphere(4)
    V = np.random.default_rng(0).random((F.max() + 1, 3))  # every box overlaps many others
    assert has_self_intersection(V, F)
    assert len(self_intersections(V, F, max_pairs=10)) == 10


def test_subdivided_mesh_has_no_self_intersection():
    """Midpoint children lie in their parent's plane only up to round-off; a float-only sign
    reads some of their corner touches as crossings (a randomly rotated sphere shows it)."""
    from scipy.spatial.transform import Rotation
    from foil_addon.core.geometry.mesh import subdivide_midpoint
    V, F = icosphere(2, 1.0)
    V = Rotation.random(random_state=5).apply(V) * 0.137 + [0.31, -0.07, 0.5]
    for _ in range(2):
        F, prolong = subdivide_midpoint(F, len(V))
        V = prolong @ V
    assert len(self_intersections(V, F)) == 0


def _pieces_of_one_face(seed):
    """A rotated triangle cut by three midpoint subdivisions: its 64 pieces lie in its plane
    only up to round-off. Every pair of pieces, and whether the two share a corner."""
    from scipy.spatial.transform import Rotation
    from foil_addon.core.geometry.mesh import subdivide_midpoint
    V = Rotation.random(random_state=seed).apply(np.eye(3)) * 0.37 + [0.2, -0.4, 0.9]
    F = np.array([[0, 1, 2]])
    for _ in range(3):
        F, prolong = subdivide_midpoint(F, len(V))
        V = prolong @ V
    i, j = np.triu_indices(len(F), 1)
    return V[F[i]], V[F[j]], (F[i][:, :, None] == F[j][:, None, :]).any(axis=(1, 2))


@pytest.mark.parametrize("seed", [2, 9])
def test_float_separation_parts_pieces_of_one_face_that_share_no_corner(seed):
    from foil_addon.core.geometry.tritri import separated
    P, Q, shared = _pieces_of_one_face(seed)
    apart = separated(P, Q)
    assert apart[~shared].all()
    assert not apart[shared].any()          # touching pieces: the gap is round-off, never enough


def test_float_separation_never_parts_triangles_that_barely_touch():
    """Q's corner placed on P (up to round-off) or a hair off it: whatever the exact signs say,
    the float filter must not call apart a pair that meets."""
    from foil_addon.core.geometry.tritri import _triangles_intersect, separated
    rng = np.random.default_rng(5)
    P = rng.random((20000, 3, 3))
    w = rng.dirichlet([1, 1, 1], size=20000)
    Q = rng.random((20000, 3, 3))
    normal = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    offset = rng.choice([0.0, 1e-16, -1e-16, 1e-13], size=20000)[:, None] * normal
    Q[:, 0] = np.einsum("nk,nkc->nc", w, P) + offset
    meets = _triangles_intersect(P, Q)
    assert 0.05 < meets.mean() < 0.95            # both verdicts occur at this scale
    assert not (separated(P, Q) & meets).any()


def test_pieces_of_one_face_need_no_exact_arithmetic(monkeypatch):
    """Nearly coplanar pairs are what sends the orientation signs to exact arithmetic; the float
    separation settles those that share no corner before any sign is taken."""
    from foil_addon.core.geometry import exact
    P, Q, shared = _pieces_of_one_face(4)

    def no_exact(*args):
        raise AssertionError("exact arithmetic was needed")

    monkeypatch.setattr(exact, "_exact_signs", no_exact)
    assert not triangles_intersect(P[~shared], Q[~shared]).any()
    with pytest.raises(AssertionError, match="exact arithmetic"):
        triangles_intersect(P[shared], Q[shared])      # touching ones still go the exact way


def test_exact_orientation_sign_of_nearly_coplanar_points():
    from fractions import Fraction
    from foil_addon.core.geometry.exact import orient
    rng = np.random.default_rng(11)
    a, b, c = rng.random((3, 2000, 3))
    d = a + 0.37 * (b - a) + 0.21 * (c - a) + rng.normal(scale=1e-17, size=(2000, 3))
    got = np.sign(orient(a, b, c, d))

    def exact(p, q, r, s):
        u, v, w = ([Fraction(float(x)) - Fraction(float(y)) for x, y in zip(t, p)] for t in (q, r, s))
        det = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
               + u[2] * (v[0] * w[1] - v[1] * w[0]))
        return (det > 0) - (det < 0)

    want = np.array([exact(*(t[i] for t in (a, b, c, d))) for i in range(2000)])
    assert len(set(want.tolist())) > 1         # the cases are really on the edge
    assert np.array_equal(got, want)
