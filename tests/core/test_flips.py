"""Edge flips of the finished foil: better angles, the same surface, no point let out, no frame
folded."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import cKDTree

from foil_addon.core.remesh import flips
from foil_addon.core.remesh.quads import Quads
from foil_addon.core.geometry import quality
from foil_addon.core.geometry.topology import edge_topology


def rhombus_pyramid(lift=0.0):
    """A pyramid under a long rhombus A B C D (apex below), its top split along the long
    diagonal A-C into two thin triangles. ``lift`` raises A and C: the top folds along A-C."""
    x = np.array([[0, 0, lift], [2, -0.5, 0], [4, 0, lift], [2, 0.5, 0], [2, 0, -1]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3], [1, 0, 4], [2, 1, 4], [3, 2, 4], [0, 3, 4]])
    return x, faces


def no_history(ids):
    return iter(())


def flip(x, faces, points=None, history=no_history):
    points = np.zeros((0, 3)) if points is None else np.asarray(points, float)
    return flips.improve_by_flips(x, faces, points, cKDTree(points), 1e-6, history)


def edges(faces):
    return {tuple(sorted(e)) for f in faces for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}


def test_quads_name_every_edge_once_with_its_two_faces_in_order():
    x, faces = rhombus_pyramid()
    quads = Quads.of(faces, len(x))
    assert len(quads.p) == len(edges(faces)) == 9
    for p, q, c1, c2, f1, f2 in zip(*quads[:6]):
        assert (p, q, c1) in {tuple(np.roll(faces[f1], k)) for k in range(3)}
        assert (q, p, c2) in {tuple(np.roll(faces[f2], k)) for k in range(3)}


def test_the_thin_top_trades_its_long_diagonal_and_nothing_else_changes():
    x, faces = rhombus_pyramid()
    new, made = flip(x, faces)
    assert made == 1
    assert (1, 3) in edges(new) and (0, 2) not in edges(new)
    assert edge_topology(new).valid_closed_manifold
    before, after = quality.triangle_min_angles(x, faces), quality.triangle_min_angles(x, new)
    assert after.min() > before.min() + 10.0
    np.testing.assert_allclose(quality.face_areas(x, new).sum(), quality.face_areas(x, faces).sum())
    # the sides meet the top at far more than MAX_DIHEDRAL: they keep their edges
    assert sorted(map(tuple, np.sort(new[2:], axis=1))) == sorted(map(tuple, np.sort(faces[2:], axis=1)))


def test_a_fold_sharper_than_the_limit_is_kept():
    x, faces = rhombus_pyramid(lift=0.5)      # the two top faces meet at about 90 degrees
    assert flip(x, faces)[1] == 0


def test_a_flip_that_would_make_a_sharp_crease_is_refused():
    x, faces = rhombus_pyramid()
    # the two top faces meet 28 degrees from flat along A-C, but B and D stand high above it:
    # along B-D the flipped faces would meet at 136 degrees
    x[:4] = [[1.9, 0, 0], [2, -1, 0.25], [2.1, 0, 0], [2, 1, 0.25]]
    assert flip(x, faces)[1] == 0


def test_a_frame_in_which_the_flipped_faces_fold_back_keeps_the_diagonal():
    x, faces = rhombus_pyramid()
    earlier = x.copy()
    earlier[:4] = [[1.98, 0, 0], [2, -0.5, 0.49], [2.02, 0, 0], [2, 0.5, 0.49]]  # new crease 175
    assert flip(x, faces, history=lambda ids: iter([earlier[ids], x[ids]]))[1] == 0


def test_a_point_under_a_ridge_keeps_it():
    x, faces = rhombus_pyramid(lift=0.1)      # a shallow ridge along A-C
    assert flip(x, faces)[1] == 1
    under_the_ridge = [[2.0, 0.0, 0.05]]       # inside the tetrahedron the flip would cut off
    assert flip(x, faces, under_the_ridge)[1] == 0
    below_the_new_faces = [[2.0, 0.0, -0.05]]
    assert flip(x, faces, below_the_new_faces)[1] == 1


def test_a_frame_in_which_the_new_triangles_would_fold_keeps_the_diagonal():
    x, faces = rhombus_pyramid()
    earlier = x.copy()
    earlier[0] = [2.2, 0.0, 0.0]    # A inside the triangle B C D: the quad is not convex then
    assert np.all(quality.triangle_min_angles(earlier, faces[:2]) > 0)

    def history(ids):
        yield earlier[ids]
        yield x[ids]

    assert flip(x, faces, history=history)[1] == 0
    assert flip(x, faces, history=lambda ids: iter([x[ids]]))[1] == 1


@pytest.mark.parametrize("seed", [0, 1])
def test_a_crumpled_sphere_gains_angles_and_stays_closed(seed):
    from foil_addon.core.model.sphere import initial_foil
    x, faces = initial_foil(400, np.zeros(3), 1.0)
    rng = np.random.default_rng(seed)
    x = x * (1.0 + 0.02 * rng.standard_normal(len(x)))[:, None]   # still star-shaped
    x += 0.01 * rng.standard_normal(x.shape)
    new, made = flip(x, faces)
    assert made > 0
    top = edge_topology(new)
    assert top.valid_closed_manifold and top.genus == 0
    assert not quality.has_self_intersection(x, new)
    assert np.percentile(quality.triangle_min_angles(x, new), 5) > \
        np.percentile(quality.triangle_min_angles(x, faces), 5)


def test_a_flip_that_would_cut_through_another_sheet_is_taken_back():
    x, faces = rhombus_pyramid(lift=0.1)      # flipping the ridge A-C lowers the top to z = 0
    assert flip(x, faces)[1] == 1
    # a small closed tetrahedron inside, straddling z = 0 under the ridge: the old top clears it,
    # the flipped one would cut it
    tet = np.array([[1.98, -0.02, -0.02], [2.02, -0.02, -0.02], [2.0, 0.02, -0.02], [2.0, 0.0, 0.03]])
    tet_faces = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]) + len(x)
    both_x, both_faces = np.vstack([x, tet]), np.vstack([faces, tet_faces])
    assert not quality.has_self_intersection(both_x, both_faces)
    new, made = flip(both_x, both_faces)
    assert made == 0 and not quality.has_self_intersection(both_x, new)
    np.testing.assert_array_equal(new, both_faces)


def small_tet(dz, offset):
    """A small closed tetrahedron around (2, 0, dz), its vertices numbered from ``offset``."""
    tet = np.array([[1.98, -0.02, -0.02], [2.02, -0.02, -0.02], [2.0, 0.02, -0.02],
                    [2.0, 0.0, 0.03]]) + [0.0, 0.0, dz]
    return tet, np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]) + offset


def test_a_crowded_quad_flips_only_if_no_recorded_frame_would_cross():
    """Near a crowded corner (another sheet came close at some step) the flip waits for the last
    pass, which tests the new faces in every frame: here an inner sheet lay right under the ridge
    in one frame (the flipped top would cut it there) and deep below in the final foil."""
    x, faces = rhombus_pyramid(lift=0.1)
    final_tet, tet_faces = small_tet(-0.4, len(x))
    final, both = np.vstack([x, final_tet]), np.vstack([faces, tet_faces])
    points = np.zeros((0, 3))
    crowded = np.zeros(len(final), dtype=bool)
    crowded[[3, 5, 6, 7, 8]] = True            # D and the inner sheet: they came close

    def history(*tet_heights):
        frames = [np.vstack([x, small_tet(dz, 0)[0]]) for dz in tet_heights]
        return lambda ids: (frame[ids] for frame in frames)

    def run(hist, crowd, supports=None):
        return flips.improve_by_flips(final, both, points, cKDTree(points), 1e-6, hist, crowd,
                                      supports)

    def coarse_first_frame(d_made_of):
        """Supports saying the first frame is of a coarser mesh: A, B, C are its vertices 0-2
        and D is made of ``d_made_of``; the final frame has the final topology."""
        def supports(ids):
            made_of = np.column_stack([100 + ids, np.full((len(ids), 2), -1)])
            made_of[np.isin(ids, [0, 1, 2, 3])] = [[0, -1, -1], [1, -1, -1], [2, -1, -1],
                                                   d_made_of]
            return [made_of, None]
        return supports

    assert not quality.has_self_intersection(final, both)
    new, made = run(history(-0.4, 0.0), crowded)
    assert made == 0
    np.testing.assert_array_equal(new, both)
    new, made = run(history(-0.4, -0.3), crowded)      # every frame clear of the new faces
    assert made == 1 and (1, 3) in edges(new)
    assert not quality.has_self_intersection(final, new)
    # away from crowded corners the frames are not tested exactly: the same flip goes through
    assert run(history(-0.4, 0.0), None)[1] == 1
    # nor in a frame of a coarser mesh where the quad lies inside one face (a valid frame keeps
    # every other face clear of it); a quad across faces is tested there as in any frame
    assert run(history(0.0, -0.4), crowded, coarse_first_frame([0, 2, -1]))[1] == 1
    assert run(history(0.0, -0.4), crowded, coarse_first_frame([3, -1, -1]))[1] == 0
    assert run(history(-0.4, 0.0), crowded, coarse_first_frame([0, 2, -1]))[1] == 0


@pytest.fixture(scope="module")
def star_prism_runs():
    from foil_addon.core import FoilParams, wrap
    from foil_testkit import clouds
    cloud = clouds.star_prism(n=2000, seed=0)
    params = FoilParams(target_vertices=2562)
    return cloud, wrap(cloud.points, params), wrap(cloud.points, params.replace(edge_flips=False))


def test_flips_move_no_vertex_and_raise_the_worst_angles(star_prism_runs):
    _, flipped, plain = star_prism_runs
    np.testing.assert_array_equal(flipped.vertices, plain.vertices)
    np.testing.assert_array_equal(flipped.frames, plain.frames)
    assert edges(flipped.faces) != edges(plain.faces)
    assert flipped.edge_flips > 0 and plain.edge_flips == 0
    assert len(edges(flipped.faces)) == len(edges(plain.faces))
    angles = [quality.triangle_min_angles(r.vertices, r.faces) for r in (flipped, plain)]
    assert np.percentile(angles[0], 5) > np.percentile(angles[1], 5)


def test_every_frame_stays_valid_with_the_flipped_faces(star_prism_runs):
    cloud, flipped, _ = star_prism_runs
    top = edge_topology(flipped.faces)
    assert top.valid_closed_manifold and top.genus == 0
    for frame in flipped.frames.astype(float):
        assert not quality.degenerate_faces(frame, flipped.faces).any()
        assert not quality.has_self_intersection(frame, flipped.faces)
    diag = quality.bbox_diagonal(cloud.points)
    assert quality.enclosure(flipped.vertices, flipped.faces, cloud.points, 1e-3 * diag).all()


def test_the_point_search_in_chunks_finds_what_one_search_finds(monkeypatch):
    from foil_addon.core.model.sphere import initial_foil
    x, faces = initial_foil(400, np.zeros(3), 1.0)
    rng = np.random.default_rng(3)
    x = x * (1.0 + 0.08 * rng.standard_normal(len(x)))[:, None]   # irregular: flips to make
    ends = np.array(sorted(edges(faces)))
    ends = ends[rng.random(len(ends)) < 0.4]
    points = 0.995 * (x[ends[:, 0]] + x[ends[:, 1]]) / 2     # just under some edges
    free, whole = flip(x, faces)[1], flip(x, faces, points)
    assert 0 < whole[1] < free                   # some flips are refused for the points
    monkeypatch.setattr(flips, "SEARCH_CHUNK", 7)
    chunked = flip(x, faces, points)
    np.testing.assert_array_equal(whole[0], chunked[0])


def test_a_quad_inside_one_face_of_a_coarser_mesh_is_found_from_its_supports():
    """Twice subdivided, an icosahedron's edges inside one of its faces have both their faces in
    that face's plane; those across its edges do not. The supports (the coarse vertices each fine
    vertex is made of) must tell them apart."""
    from foil_addon.core.geometry.mesh import row_columns, subdivide_midpoint
    from foil_testkit.testshapes import icosphere
    coarse, faces = icosphere(0)
    pick = sp.identity(len(coarse), format="csr")
    for _ in range(2):
        faces, prolong = subdivide_midpoint(faces, pick.shape[0])
        pick = prolong @ pick
    x = pick @ coarse
    support = row_columns(pick)
    assert support.shape == (len(x), 3)
    quads = Quads.of(faces, len(x))
    normal = np.cross(x[faces[:, 1]] - x[faces[:, 0]], x[faces[:, 2]] - x[faces[:, 0]])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    same_plane = np.einsum("ij,ij->i", normal[quads.f1], normal[quads.f2]) > 1 - 1e-9
    inside = flips._inside_one_face(support, np.concatenate(quads.flipped()))
    np.testing.assert_array_equal(inside, np.tile(same_plane, 2))
    assert 0 < same_plane.mean() < 1
