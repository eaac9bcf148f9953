"""Rows in space-filling-curve order: the cloud's points and the initial sphere's vertices."""

import numpy as np

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry.spatial_order import morton_order
from foil_addon.core.geometry.topology import edge_topology
from foil_addon.core.model.cloud import Cloud
from foil_addon.core.model.sphere import fibonacci_sphere, initial_foil
from foil_testkit import clouds


def _step_between_rows(points):
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).mean())


def test_morton_order_is_a_permutation_that_keeps_neighbouring_rows_near():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(5000, 3))
    order = morton_order(points)
    assert np.array_equal(np.sort(order), np.arange(len(points)))
    # Consecutive rows of a random order are as far apart as any two points; along the curve
    # they are mostly neighbours.
    assert _step_between_rows(points[order]) < 0.2 * _step_between_rows(points)


def test_points_in_one_cell_are_ordered_by_their_coordinates_whatever_their_rows():
    points = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [1e-9, 0.0, 0.0], [0.0, 1e-9, 0.0]])
    for rows in ([0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1]):
        shuffled = points[rows]
        np.testing.assert_array_equal(shuffled[morton_order(shuffled)], points[[0, 3, 2, 1]])


def test_the_initial_sphere_is_the_paper_lattice_numbered_along_the_curve():
    x, faces = initial_foil(500, np.zeros(3), 1.0)
    lattice = fibonacci_sphere(500)
    assert {tuple(p) for p in x} == {tuple(p) for p in lattice}
    assert edge_topology(faces).valid_closed_manifold
    assert _step_between_rows(x) < 0.5 * _step_between_rows(lattice)


def test_the_cloud_keeps_its_rows_in_curve_order_and_maps_them_back():
    rng = np.random.default_rng(4)
    points = rng.normal(size=(3000, 3))
    points = np.vstack([points, points[:500]])               # 500 repeated rows
    cloud = Cloud.from_points(points)
    assert len(cloud.points) == 3000
    np.testing.assert_allclose(cloud.to_cloud(cloud.points), points[cloud.source], atol=1e-12)
    # Every input row joins the point it coincides with.
    np.testing.assert_allclose(cloud.to_cloud(cloud.points[cloud.merged_into]), points,
                               atol=1e-12)
    assert np.array_equal(cloud.to_input_rows(np.array([-1, 7])), [-1, cloud.source[7]])
    assert _step_between_rows(cloud.points) < 0.2 * _step_between_rows(points)


def test_a_cloud_in_another_row_order_gives_the_same_foil():
    points = clouds.l_prism(400).points
    rows = np.random.default_rng(6).permutation(len(points))
    params = FoilParams(target_vertices=642)
    first, second = wrap(points, params), wrap(points[rows], params)
    np.testing.assert_array_equal(first.vertices, second.vertices)
    np.testing.assert_array_equal(first.faces, second.faces)
    # The snapped points name the same cloud points, as rows of each input.
    named = lambda r, pts: pts[r.snapped_point[r.snapped_point >= 0]]
    np.testing.assert_array_equal(named(first, points), named(second, points[rows]))
