"""End-to-end wraps through the public API: validity, the paper's box, history, input handling."""

import numpy as np
from scipy.spatial import cKDTree
import pytest

from foil_addon.core import FoilParams, FoilSimulation, wrap
from foil_testkit import clouds
from foil_addon.core.geometry import quality
from foil_addon.core.geometry.distance import chamfer_hausdorff
from foil_addon.core.geometry.intersect import self_intersections
from foil_addon.core.geometry.mesh import edge_lengths
from foil_addon.core.geometry.topology import edge_topology

SMALL = FoilParams(target_vertices=2562)


@pytest.fixture(scope="module")
def box_result():
    return wrap(clouds.paper_box().points, SMALL)


def assert_valid_foil(result, points):
    top = edge_topology(result.faces)
    assert top.valid_closed_manifold, top
    assert top.genus == 0 and top.components == 1
    assert len(self_intersections(result.vertices, result.faces)) == 0
    assert not quality.degenerate_faces(result.vertices, result.faces).any()
    assert np.isfinite(result.vertices).all()


def test_box_is_a_valid_closed_foil(box_result):
    assert_valid_foil(box_result, clouds.paper_box().points)
    assert box_result.converged, box_result.message


def test_box_reaches_every_point_including_the_four_dents(box_result):
    points = clouds.paper_box().points
    diag = quality.bbox_diagonal(points)
    from foil_addon.core.geometry.distance import point_mesh_distance
    distance = point_mesh_distance(box_result.vertices, box_result.faces, points)
    assert distance.max() <= 1e-3 * diag
    assert box_result.fixed.sum() == len(points)        # one foil vertex pinned on each point


def test_box_triangles_are_well_shaped(box_result):
    # 45 degrees: the convex hull of the 12 points and ball pivoting's few open triangles have
    # their p5 there; the settle must keep smoothing the membrane between the pins to beat them.
    angles = quality.triangle_min_angles(box_result.vertices, box_result.faces)
    assert np.percentile(angles, 5) >= 45.0
    assert np.median(angles) >= 35.0


def test_history_is_on_the_final_topology(box_result):
    r = box_result
    k = len(r.frames)
    assert r.frames.shape == (k, len(r.vertices), 3) and k >= 3
    np.testing.assert_allclose(r.frames[-1], r.vertices, atol=1e-5)
    for key, values in r.stats.items():
        assert len(values) == k, key
    assert np.all(np.diff(r.stats["iteration"]) >= 0)
    # The first frame is the initial sphere: its vertices are there (but those a fin collapse
    # merged), and the refined ones lie on its chords, inside it.
    first = r.frames[0].astype(float)
    sphere = FoilSimulation(clouds.paper_box().points, SMALL).positions
    centre = sphere.mean(axis=0)
    radius = np.linalg.norm(sphere - centre, axis=1)
    assert radius.std() < 1e-3 * radius.mean()
    gap, _ = cKDTree(first).query(sphere)
    assert np.count_nonzero(gap < 1e-5 * radius.mean()) >= len(sphere) - 2 * r.collapses
    assert (np.linalg.norm(first - centre, axis=1) <= radius.max() * (1 + 1e-5)).all()
    # Every recorded frame is a valid closed surface too (a coarse one after exact prolongation).
    assert edge_topology(r.faces).valid_closed_manifold


def test_the_last_frame_s_statistics_measure_it(box_result):
    r = box_result
    edges = np.unique(np.sort(r.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    lengths = edge_lengths(r.vertices, edges)
    shortest = np.full(len(r.vertices), np.inf)
    np.minimum.at(shortest, edges.ravel(), np.repeat(lengths, 2))
    assert r.stats["mean_nn_distance"][-1] == pytest.approx(shortest.mean(), rel=1e-9)
    assert r.stats["min_angle"][-1] == pytest.approx(
        quality.triangle_min_angles(r.vertices, r.faces).min(), abs=1e-9)


def test_snapping_puts_at_most_one_vertex_on_a_point(box_result):
    taken = box_result.snapped_point[box_result.fixed]
    assert len(np.unique(taken)) == len(taken)
    assert np.all(box_result.snapped_point[~box_result.fixed] == -1)


@pytest.fixture(scope="module")
def four_result():
    return wrap(clouds.paper_four_points().points, SMALL)


def test_four_coplanar_points_end_as_a_closed_foil_through_them(four_result):
    points, r = clouds.paper_four_points().points, four_result
    assert_valid_foil(r, points)
    assert r.converged
    enclosed = quality.enclosure(r.vertices, r.faces, points, 1e-3 * quality.bbox_diagonal(points))
    assert enclosed.all()


def test_four_coplanar_points_pillow_is_thin(four_result):
    extent = np.ptp(four_result.vertices, axis=0)
    assert extent.min() < 0.25 * extent.max()


def test_four_coplanar_points_pillow_has_even_triangles(four_result):
    # 45 degrees: ball pivoting's two open triangles over the four points. The sphere's lattice
    # is stretched towards the four pins; one smoothing pass a step leaves it so (p5 39.9).
    angles = quality.triangle_min_angles(four_result.vertices, four_result.faces)
    assert np.percentile(angles, 5) >= 45.0


def test_sphere_cloud_converges_valid():
    cloud = clouds.sphere(2000, seed=0)
    r = wrap(cloud.points, SMALL)
    assert_valid_foil(r, cloud.points)
    assert r.converged, r.message


def test_sphere_cloud_encloses_every_point():
    cloud = clouds.sphere(2000, seed=0)
    r = wrap(cloud.points, SMALL)
    diag = quality.bbox_diagonal(cloud.points)
    assert quality.enclosure(r.vertices, r.faces, cloud.points, 1e-3 * diag).all()


def test_every_length_scales_with_the_cloud():
    """In the unit frame the first steps are the same at any scale: an absolute length anywhere
    (a tolerance, a thickness, a step) would part them at once. (Rounding parts them later, once
    a guard's yes-or-no decision amplifies it: here after 99 steps.)"""
    points = clouds.paper_box().points
    runs = [FoilSimulation(points * s + 7.0 * s, SMALL) for s in (1.0, 1e-3, 1e3)]
    for _ in range(90):
        for sim in runs:
            sim.step()
        for sim in runs[1:]:
            np.testing.assert_allclose(sim.x, runs[0].x, atol=1e-9)
            np.testing.assert_array_equal(sim.fixed, runs[0].fixed)


def test_same_shape_in_millimetres_and_kilometres():
    """The whole run ends in the same shape at any scale. Not the same vertices: the guard's
    yes-or-no decisions amplify rounding, so flipping the last bit of the input at scale 1 moves
    vertices by up to 8e-3 along the surface, as scaling does; the shapes differ by 2-5e-4."""
    points = clouds.paper_box().points
    base = wrap(points, SMALL)
    for scale in (1e-3, 1e3):
        scaled = wrap(points * scale + 7.0 * scale, SMALL)
        vertices = (scaled.vertices - 7.0 * scale) / scale
        apart = chamfer_hausdorff(vertices, scaled.faces, base.vertices, base.faces)
        assert apart.chamfer < 1e-3 and apart.hausdorff < 2e-2   # the box's half-width is 1
        assert abs(scaled.iterations - base.iterations) <= 0.05 * base.iterations
        tol = 1e-3 * quality.bbox_diagonal(points)
        assert quality.enclosure(vertices, scaled.faces, points, tol).all()


def test_deterministic():
    points = clouds.sphere(500, seed=3).points
    a, b = wrap(points, SMALL), wrap(points, SMALL)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)


def test_stepwise_interface_is_what_wrap_runs():
    points = clouds.paper_box().points
    sim = FoilSimulation(points, SMALL)
    infos = list(sim.steps())
    assert infos[-1].done and sim.done
    assert [i.iteration for i in infos] == list(range(1, len(infos) + 1))
    assert any(i.topology_changed for i in infos)
    np.testing.assert_array_equal(sim.result().vertices, wrap(points, SMALL).vertices)


def test_source_points_are_not_modified():
    points = clouds.sphere(300, seed=1).points.copy()
    before = points.copy()
    wrap(points, SMALL)
    np.testing.assert_array_equal(points, before)


@pytest.mark.parametrize("points, words", [
    (np.zeros((0, 3)), "empty"),
    (np.zeros((5, 2)), "shape"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 0]] * 2, float), "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]] * 3, float), "distinct"),
    ([["a", "b", "c"]] * 4, "numbers"),
])
def test_bad_points_raise_a_clear_value_error(points, words):
    with pytest.raises(ValueError, match=words):
        wrap(points)


@pytest.mark.parametrize("field, value", [
    ("pressure", -1.0), ("stiffness", 0.0), ("epsilon", 0.0), ("epsilon", -1e-3),
    ("smoothing", 1.5), ("max_iterations", 0), ("integrator", "rk4"), ("resolution", 3),
    ("time_step", float("nan")), ("distance_factor_strength", -1.0), ("smoothing_passes", 0),
    ("split_length", 1.0), ("split_length", -2.0), ("collapse_length", 1.0),
    ("collapse_length", -0.1), ("collapse_length", float("nan")),
])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        FoilParams(**{field: value})


def test_duplicates_collinear_and_coplanar_clouds_are_handled():
    rng = np.random.default_rng(0)
    square = rng.uniform(-1, 1, (200, 3)) * [1, 1, 0]
    line_plus = np.vstack([np.linspace(0, 1, 50)[:, None] * [1, 0, 0], [[0, 0.1, 0], [0, 0, 0.1]]])
    for points in (square, np.vstack([square, square]), line_plus):
        r = wrap(points, FoilParams(target_vertices=642, max_iterations=600))
        assert edge_topology(r.faces).valid_closed_manifold
        assert np.isfinite(r.vertices).all()


def test_a_blow_up_is_stopped_with_advice_and_the_last_valid_state():
    points = clouds.paper_box().points
    r = wrap(points, FoilParams(target_vertices=642, time_step=50.0, integrator="euler",
                                damping=1e-6, max_iterations=300))
    assert np.isfinite(r.vertices).all()
    assert edge_topology(r.faces).valid_closed_manifold
    if not r.converged:
        assert "time_step" in r.message or "max_iterations" in r.message


def test_a_foil_that_settles_through_itself_retreats_and_settles_again():
    """Settling at the finest level with a failed validation goes back to the last valid state,
    more gently, instead of ending the run unconverged."""
    from foil_addon.core.simulation import VALIDATE_EVERY
    sim = FoilSimulation(clouds.sphere(600, seed=3).points, FoilParams())
    real_validate, failed, calls = sim._validate, [], []

    def validate_failing_once_at_the_settle():
        # The periodic check is the first of its iteration; the settle check is any other.
        periodic = sim.iteration % VALIDATE_EVERY == 0 and sim.iteration not in calls
        calls.append(sim.iteration)
        at_settle = sim.level_index == sim.plan.subdivisions and not periodic
        if at_settle and not failed:
            failed.append(sim.iteration)
            return False
        return real_validate()

    sim._validate = validate_failing_once_at_the_settle
    for _ in sim.steps():
        pass
    assert failed, "the run reached a settle check at the finest level"
    assert sim.converged and sim.iteration > failed[0], sim.message
    assert sim._retreats == 1


def test_the_step_cap_decays_only_late_on_the_finest_level():
    """Coarse levels never settle by decay; the finest one does after SETTLE_AFTER iterations."""
    from foil_addon.core.simulation import SETTLE_AFTER, SETTLE_DECAY
    sim = FoilSimulation(clouds.sphere(600, seed=3).points, FoilParams())
    assert sim.plan.subdivisions > 0
    sim.iteration = sim.level_start + SETTLE_AFTER + 10
    assert sim._settling() == 1.0, "a coarse level decayed"
    sim.level_index = sim.plan.subdivisions
    assert sim._settling() == pytest.approx(SETTLE_DECAY ** 10)
    sim.iteration = sim.level_start + SETTLE_AFTER
    assert sim._settling() == 1.0


def test_once_the_step_cap_has_decayed_only_snaps_move_the_foil(monkeypatch):
    """The settle stills every move of a step near the cloud, smoothing included, so contacts that
    chatter come to rest; a vertex that snaps onto a point still jumps there (and may be put half
    back), and foil farther than SETTLE_SMOOTHING_REACH edges from every point keeps smoothing."""
    from foil_addon.core.constraints import contact
    from foil_addon.core.simulation import SETTLE_AFTER, SETTLE_SMOOTHING_REACH
    sim = FoilSimulation(clouds.sphere(600, seed=3).points, FoilParams())
    while sim.level_index < sim.plan.subdivisions:
        sim.step()
    for _ in range(5):
        sim.step()
    snapping, real_snap = np.zeros(len(sim.x), dtype=bool), contact.snap

    def snap_and_note(x, fixed, *args):
        before = fixed.copy()
        count = real_snap(x, fixed, *args)
        snapping[fixed & ~before] = True
        return count

    monkeypatch.setattr(contact, "snap", snap_and_note)
    sim.iteration = sim.level_start + SETTLE_AFTER + 150
    settle = sim._settling()
    x_old = sim.x.copy()
    edge = float(edge_lengths(x_old, sim.level.topo.edges).mean())
    sim.step()
    moved = np.linalg.norm(sim.x - x_old, axis=1)
    cap = 0.25 * edge * settle    # each of the step's moves is held to it (smoothing to 2 caps)
    near = sim.level.obstacles.real_tree.query(x_old)[0] < 0.9 * SETTLE_SMOOTHING_REACH * edge
    assert near.mean() > 0.3
    assert moved[near & ~snapping].max() <= 8 * cap
    far = ~near & ~snapping & ~sim.fixed
    assert far.any() and moved[far].max() > 8 * cap   # the foil between the points still smooths


def test_the_kept_stiffness_decay_follows_the_snaps():
    """``_edge_stiffness`` keeps the Appendix A decay for the state it saw; the forces must still
    read the decay of their own positions and fixed vertices, also after a snap is let go."""
    from foil_addon.core.model import forces
    sim = FoilSimulation(clouds.paper_box().points, SMALL)

    def same_as_fresh():
        p, st, lvl = sim.resolved, sim.state, sim.level
        rest = forces.rest_lengths(edge_lengths(st.x, lvl.topo.edges), p.rest_length_ratio,
                                   p.tension_only)
        fresh = p.stiffness * rest * forces.stiffness_decay(
            st.x, lvl.topo, st.fixed, lvl.foil_spacing, p.distance_factor_strength,
            sim.radius_of_effectiveness)
        np.testing.assert_array_equal(sim._edge_stiffness(rest), fresh)
        return rest

    while not sim.state.fixed.any():
        sim.step()
        same_as_fresh()
    rest = same_as_fresh()
    before = sim._edge_stiffness(rest)
    sim.state.let_go(sim.state.fixed.copy())       # in place: the same positions
    same_as_fresh()
    assert not np.array_equal(sim._edge_stiffness(rest), before)


def _tested_move(settling: float, onto_point: bool) -> float:
    """The displacement the epsilon test reads when vertex 0 alone moves 1e-3, starting on a
    cloud point or where the initial sphere has it (far from every point)."""
    sim = FoilSimulation(clouds.sphere(500).points)
    s = sim._begin()
    if onto_point:
        s.x_old[0] = sim.level.obstacles.real[0]
    x = s.x_old.copy()
    x[0, 0] += 1e-3
    none = np.zeros(len(x), dtype=bool)
    moved, _ = sim._commit(x, s._replace(settling=settling), np.zeros_like(x), none, none)
    return moved


def test_the_settle_counts_far_moves_at_a_quarter():
    """Far from every point nothing holds the foil and the smoothing only evens it: in the
    settle its moves count FAR_MOVES times less; near a point, and before the settle, in full."""
    from foil_addon.core.simulation import FAR_MOVES
    assert _tested_move(0.5, onto_point=False) == pytest.approx(1e-3 / FAR_MOVES)
    assert _tested_move(0.5, onto_point=True) == pytest.approx(1e-3)
    assert _tested_move(1.0, onto_point=False) == pytest.approx(1e-3)


def test_the_settle_ends_the_finest_level_once_its_cap_is_below_half_epsilon():
    """Snaps are not capped: in the settle one after another would hold the level (this L prism's
    last step snaps 3 vertices, tens of epsilon each), though no move the cap bounds can reach
    epsilon any more. The level ends at its first step capped below SETTLED_CAP epsilon."""
    from foil_addon.core.simulation import SETTLED_CAP
    sim = FoilSimulation(clouds.l_prism(n=500, seed=7).points, SMALL)
    steps = []
    advance = sim._advance

    def traced(displacement, drift, snapped, s):
        steps.append((s, displacement, snapped))
        return advance(displacement, drift, snapped, s)

    sim._advance = traced
    for _ in sim.steps():
        pass
    eps = sim.resolved.epsilon
    assert sim.converged, sim.message
    below = [s.cap < SETTLED_CAP * eps for s, _, _ in steps]
    assert below[-1] and not any(below[:-1])
    last, displacement, snapped = steps[-1]
    assert last.settling < 1.0 and (displacement >= eps or snapped > 0)   # the test alone goes on
