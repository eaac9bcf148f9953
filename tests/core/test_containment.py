"""The enclosure invariant: closest features, signed depths and the per-step guard."""

import numpy as np
import pytest

from foil_testkit import clouds
from foil_testkit.threads import recorded_runs
from foil_addon.core.geometry import quality
from foil_addon.core import wrap, FoilParams
from foil_addon.core.geometry.closest import closest_on_triangles, squared_distances
from foil_addon.core.geometry.mesh import vertex_faces
from foil_addon.core.geometry.vectors import dot
from foil_addon.core.guards.containment import Containment
from foil_addon.core.guards.depths import signed_depths
from foil_addon.core.geometry.distance import point_mesh_distance, point_triangle_sq
from foil_addon.core.geometry.mesh import Topology, edge_face_pairs, face_edge_index
from foil_addon.core.model.sphere import initial_foil
from foil_addon.core.geometry.winding import winding_numbers_exact
from scipy.spatial import cKDTree


def test_closest_points_match_an_independent_distance():
    rng = np.random.default_rng(3)
    a, b, c = rng.normal(size=(3, 500, 3))
    p = rng.normal(size=(500, 3)) * 2.0
    closest, feature, weights = closest_on_triangles(p, a, b, c)
    np.testing.assert_allclose(np.linalg.norm(p - closest, axis=1) ** 2,
                               point_triangle_sq(p, a, b, c), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(weights[:, :1] * a + weights[:, 1:2] * b + weights[:, 2:] * c,
                               closest, atol=1e-12)
    assert set(np.unique(feature)) == set(range(7))   # every region was exercised


def test_squared_distances_from_dot_products_match_an_independent_distance():
    rng = np.random.default_rng(5)
    a, b, c = rng.normal(size=(3, 2000, 3))
    p = rng.normal(size=(2000, 3)) * 2.0
    p[:200] = a[:200] + 0.3 * (b[:200] - a[:200]) + 0.3 * (c[:200] - a[:200])   # in the face
    ab, ac, ap = b - a, c - a, p - a
    e, f, g = dot(ab, ab), dot(ab, ac), dot(ac, ac)
    sq = squared_distances(dot(ap, ap), dot(ab, ap), dot(ac, ap), e, f, g, 1.0 / (e * g - f * f))
    np.testing.assert_allclose(sq, point_triangle_sq(p, a, b, c), rtol=1e-9, atol=1e-12)


def _sphere(n=400):
    x, faces = initial_foil(n, np.zeros(3), 1.0)
    topo = Topology.from_faces(faces, len(x))
    return x, topo, vertex_faces(topo)


def _depths_near(x, topo, around, q):
    """signed_depths of points q, each starting from its nearest foil vertex."""
    _, nearest = cKDTree(x).query(q)
    face_edges = face_edge_index(topo)
    return signed_depths(x, topo, around, face_edges, edge_face_pairs(face_edges, len(topo.edges)),
                         q, nearest)


def _bumpy_sphere_and_points(bumps, seed, n, lo, hi):
    """The 400-vertex sphere with radii jittered by ``bumps``, and n points at radii between
    ``lo`` and ``hi``."""
    x, topo, around = _sphere()
    rng = np.random.default_rng(seed)
    x = x * (1.0 + bumps * rng.uniform(-1, 1, size=(len(x), 1)))
    dirs = rng.normal(size=(n, 3))
    q = dirs / np.linalg.norm(dirs, axis=1)[:, None] * rng.uniform(lo, hi, size=(n, 1))
    return x, topo, around, q


def test_depths_are_the_distances_to_the_whole_foil():
    """On a gently bumped sphere the closest face of the whole foil lies around each nearby point's
    nearest vertex: the local search (one gather of the faces' frames) must find it, to round-off."""
    x, topo, around, q = _bumpy_sphere_and_points(0.04, 1, 3000, 0.9, 1.1)
    found = _depths_near(x, topo, around, q)
    exact = point_mesh_distance(x, topo.faces, q)
    np.testing.assert_allclose(np.abs(found.depth), exact, rtol=1e-9, atol=1e-12)
    corners = x[topo.faces[found.face]]
    np.testing.assert_allclose(point_triangle_sq(q, *corners.transpose(1, 0, 2)), exact ** 2,
                               rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("bumps", [0.0, 0.04])
def test_signs_agree_with_the_winding_number_near_the_surface(bumps):
    """On the sphere and on a bumpy one (saddles and dents: vertex and edge pseudo-normals)."""
    x, topo, around, q = _bumpy_sphere_and_points(bumps, 0, 4000, 0.95, 1.05)
    depth = _depths_near(x, topo, around, q).depth
    inside = winding_numbers_exact(x, topo.faces, q) > 0.5
    clear = np.abs(depth) > 1e-9
    assert np.array_equal(depth[clear] > 0, inside[clear])


def test_guard_keeps_points_inside_and_lets_the_rest_move():
    x, topo, around = _sphere()
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(300, 3))
    points = dirs / np.linalg.norm(dirs, axis=1)[:, None] * 0.93   # just inside the foil
    points[:, 2] = np.abs(points[:, 2])                            # upper half only
    guard = Containment(points, allowance=1e-6)
    guard.enter_level(topo, around, x)
    assert not guard.lost.any()
    shrunk = 0.85 * x                                              # a step through every point
    moved = shrunk.copy()
    back = guard.guard(x, moved, np.zeros(len(points), dtype=bool))
    assert winding_numbers_exact(moved, topo.faces, points).min() > 0.5
    assert back.any() and not guard.undone
    lower = x[:, 2] < -0.5                                         # no point there to hold it
    np.testing.assert_allclose(moved[lower], shrunk[lower])


def test_a_point_misread_as_far_outside_is_checked_against_the_whole_foil(monkeypatch):
    """Where two sheets are within an edge the local search can start on the wrong sheet; the
    survey checks a point it reads as clearly outside from the closest face over the whole foil,
    and loses only points that really are outside."""
    x, topo, around = _sphere()
    rng = np.random.default_rng(2)
    dirs = rng.normal(size=(200, 3))
    points = dirs / np.linalg.norm(dirs, axis=1)[:, None] * 0.97
    points[:5] = x[:5] * 1.2                                       # five really outside
    guard = Containment(points, allowance=1e-6)
    real_test = Containment._test

    def misread(self, xx, ids):                                     # every point "far outside"
        found = real_test(self, xx, ids)
        return found._replace(depth=np.full(len(ids), -1.0))

    monkeypatch.setattr(Containment, "_test", misread)
    guard.enter_level(topo, around, x)
    assert np.array_equal(np.flatnonzero(guard.lost), np.arange(5))
    inside = winding_numbers_exact(x, topo.faces, points) > 0.5
    assert np.array_equal(guard.depth > 0, inside)


@pytest.mark.parametrize("seed", range(12))
def test_no_point_ends_outside_after_a_rough_step(seed):
    """Random inward and sideways moves of a few edges, points just under the foil: the guard
    puts back corners over several rounds, and a point it did not test again in a later round
    (its margin was large enough) must still be inside at the end."""
    x, topo, around = _sphere(600)
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(3000, 3))
    points = dirs / np.linalg.norm(dirs, axis=1)[:, None] * rng.uniform(0.96, 0.99, (3000, 1))
    guard = Containment(points, allowance=1e-9)
    guard.enter_level(topo, around, x)
    moved = x * rng.uniform(0.9, 1.0, (len(x), 1)) + rng.normal(scale=0.02, size=x.shape)
    guard.guard(x, moved, np.zeros(len(points), dtype=bool))
    assert not guard.undone and not guard.lost.any()
    assert winding_numbers_exact(moved, topo.faces, points).min() > 0.5


@pytest.mark.parametrize("cloud", [clouds.l_prism(800), clouds.star_prism(800)],
                         ids=["l_prism", "star_prism"])
def test_every_point_of_a_sharp_cloud_ends_inside(cloud):
    """Coarse triangles cut sharp edges; without the guard about 12% of these points end outside."""
    result = wrap(cloud.points, FoilParams(target_vertices=2562))
    diag = quality.bbox_diagonal(cloud.points)
    assert quality.enclosure(result.vertices, result.faces, cloud.points, 1e-3 * diag).all()
    assert len(quality.self_intersections(result.vertices, result.faces)) == 0
    assert result.unguarded.shape == (len(cloud.points),) and not result.unguarded.any()


def test_every_level_starts_from_depths_measured_on_it():
    """A point far inside is not tested while the foil travels towards it; a new level starts its
    travel count over, so depths from an earlier level must not carry over (a noisy 2k bunny lost
    4 points that way)."""
    from foil_addon.core.simulation import FoilSimulation
    points = clouds.torus(1500).points
    sim = FoilSimulation(points, FoilParams(target_vertices=2562, epsilon=1e-3))
    levels_seen = 0
    for info in sim.steps():
        if info.topology_changed:
            levels_seen += 1
            c = sim.containment
            fresh = Containment(sim.cloud.points, c.allowance)
            fresh.enter_level(c.level[0], c.level[1], sim.x)
            np.testing.assert_allclose(c.depth, fresh.depth, atol=1e-12)
    assert levels_seen >= 1


def test_guard_lets_the_foil_creep_onto_the_points_instead_of_freezing_above_them():
    """A whole step that would cross points used to be put back whole, and the same step was
    proposed again: the foil froze about 3% of the radius above a 6000-point sphere (and the
    zero displacement passed the epsilon test). Half a step is tried first now."""
    cloud = clouds.sphere(6000, seed=0)
    result = wrap(cloud.points, FoilParams(target_vertices=2562))
    radial = np.linalg.norm(result.vertices, axis=1) - 1.0
    assert result.converged, result.message
    assert radial.max() < 0.01, radial.max()
    diag = quality.bbox_diagonal(cloud.points)
    assert quality.enclosure(result.vertices, result.faces, cloud.points, 1e-3 * diag).all()


def test_a_deep_point_is_tested_when_a_far_sheet_sweeps_over_it():
    """The centre of a sphere is deep, and the foil around its nearest vertex does not move; the
    opposite half of the foil is pushed through it. Only the sweep rule (any vertex may have
    travelled the point's depth) calls its test."""
    x, topo, around = _sphere(600)
    centre = np.zeros((1, 3))
    guard = Containment(centre, allowance=1e-9)
    guard.enter_level(topo, around, x)
    towards = x[guard.nearest[0]] / np.linalg.norm(x[guard.nearest[0]])
    far = x @ towards < -0.2                       # far from the nearest vertex and its rings
    moved = x.copy()
    moved[far] += 1.3 * towards                    # the far sheet now lies beyond the centre
    assert winding_numbers_exact(moved, topo.faces, centre)[0] < 0.5
    guard.guard(x, moved, np.zeros(1, dtype=bool))
    assert winding_numbers_exact(moved, topo.faces, centre)[0] > 0.5


def test_a_point_over_one_sheet_of_a_pillow_is_judged_by_that_sheet():
    """A sphere flattened into a pillow: its two sheets are closer than an edge, and the nearest
    vertex to a point just outside the top sheet often lies on the bottom one, whose faces read
    the point as inside. The test also searches the faces around the other sheet's vertex."""
    x, topo, around = _sphere(400)
    x = x * np.array([1.0, 1.0, 0.02])
    rng = np.random.default_rng(5)
    top = np.flatnonzero(np.cross(x[topo.faces[:, 1]] - x[topo.faces[:, 0]],
                                  x[topo.faces[:, 2]] - x[topo.faces[:, 0]])[:, 2] > 0)
    top = top[np.linalg.norm(x[topo.faces[top]].mean(axis=1)[:, :2], axis=1) < 0.7]
    w = rng.dirichlet(np.ones(3), size=len(top))
    on_top = np.einsum("ij,ijk->ik", w, x[topo.faces[top]])
    points = np.vstack([on_top + [0, 0, 2e-3], on_top - [0, 0, 2e-3]])   # just out, just in
    outside = np.arange(len(points)) < len(top)
    assert np.array_equal(winding_numbers_exact(x, topo.faces, points) < 0.5, outside)
    guard = Containment(points, allowance=1e-9)
    guard.enter_level(topo, around, x)
    nearest_only = signed_depths(x, *guard.level, points, cKDTree(x).query(points)[1]).depth
    assert (nearest_only[outside] > 0).any()     # the nearest vertex alone misreads some
    depth = guard._test(x, np.arange(len(points))).depth
    assert np.array_equal(depth < 0, outside)


def test_a_point_nearest_a_split_midpoint_is_judged_against_the_next_vertex_too(monkeypatch):
    """A foil captured from a run (2k noisy bunny, splits on): the point's nearest vertex is a
    split edge's midpoint with five faces, and its closest face lies just beyond them. The faces
    around that vertex alone read the point 3.6e-3 inside, while it is 1.1e-3 outside, and the
    guard let it go; the faces across a narrow fan's rim are now searched as well."""
    from pathlib import Path
    from foil_addon.core.guards import depths as depths_module
    data = np.load(Path(__file__).parent / "data" / "narrow_fan.npz")
    x, faces, point = data["x"], data["faces"].astype(np.int64), data["point"][None]
    topo = Topology.from_faces(faces, len(x))
    exact = point_mesh_distance(x, faces, point)[0]
    assert winding_numbers_exact(x, faces, point)[0] < 0.5     # outside, by this much:
    assert 1e-3 < exact < 1.2e-3

    def depth():
        guard = Containment(point, 1e-4)
        guard.enter_level(topo, vertex_faces(topo), x)
        return guard.depth[0]

    assert depth() == pytest.approx(-exact, rel=1e-9)
    monkeypatch.setattr(depths_module, "NARROW_FAN", 5)   # the rule before: a five-face fan alone
    assert depth() > 3e-3


def test_narrow_and_ordinary_fans_give_the_same_depths_in_one_pass_or_two(monkeypatch):
    """``Containment._depths`` searches few points over both fan tables in one pass and many in
    two; the two ways must agree to the last bit (the simulation's trajectories depend on it).
    The bumpy sphere has narrow fans (fewer than six faces) among ordinary ones."""
    from foil_addon.core.guards import containment
    x, topo, around, points = _bumpy_sphere_and_points(0.05, 11, 3000, 0.9, 1.1)
    guard = Containment(points, allowance=1e-9)
    guard.enter_level(topo, around, x)
    starts = cKDTree(x).query(points)[1]
    assert guard.narrow[starts].any() and not guard.narrow[starts].all()
    found = []
    for padding in (0, 10 ** 9):           # two passes, then one
        monkeypatch.setattr(containment, "ONE_PASS_PADDING", padding)
        found.append(guard._depths(x, points, starts))
    assert np.array_equal(found[0].depth, found[1].depth)
    assert np.array_equal(found[0].face, found[1].face)


def test_point_tests_in_slices_on_threads_are_the_same(monkeypatch):
    """A large batch of point tests runs in slices, one per thread: each point's test reads only
    its own row, so the depths and faces are those of one pass, to the last bit."""
    from foil_addon.core.geometry import parallel
    x, topo, around, q = _bumpy_sphere_and_points(0.04, 3, 3000, 0.8, 1.0)
    guard = Containment(q, allowance=1e-4)
    guard.enter_level(topo, around, x)
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 1)
    one = guard._test(x, np.arange(len(q)))
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 3)
    monkeypatch.setattr(parallel, "BATCH_FROM", 1000)
    slices = recorded_runs(monkeypatch)
    three = guard._test(x, np.arange(len(q)))
    assert slices[0] == 3                  # the point tests, in one slice a thread
    np.testing.assert_array_equal(three.depth, one.depth)
    np.testing.assert_array_equal(three.face, one.face)


def test_the_point_face_mend_pushes_faces_out_past_shallow_points(monkeypatch):
    """Points a little outside the foil push the corners of their face out along its normal;
    points far outside (another sheet, seen through a hole) push nothing. In slices on threads the
    pushes are those of one pass, to the last bit."""
    from foil_addon.core.constraints.contact import point_face_contact
    from foil_addon.core.geometry import parallel
    x, topo, around, q = _bumpy_sphere_and_points(0.0, 5, 3000, 1.0, 1.02)
    free = np.ones(len(x), dtype=bool)
    free[::7] = False
    mend = dict(thickness=0.005, reach=0.5, depth=0.05)
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 1)
    push = point_face_contact(x, free, topo, around, q, **mend)
    moved = np.linalg.norm(push, axis=1) > 0
    assert moved.sum() > 100 and not moved[~free].any()
    assert (dot(push[moved], x[moved]) > 0).all()            # outward, on a sphere
    assert not point_face_contact(x, free, topo, around, 1.2 * q, **mend).any()
    monkeypatch.setattr(parallel, "QUERY_WORKERS", 3)
    monkeypatch.setattr(parallel, "BATCH_FROM", 1000)
    np.testing.assert_array_equal(point_face_contact(x, free, topo, around, q, **mend), push)
