"""The pressure that draws far-off foil in: its factor, and what it does to a web over a notch."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from foil_addon.core import FoilParams, wrap
from foil_testkit import clouds
from foil_addon.core.geometry import quality
from foil_addon.core.constraints.attraction import pressure_factor
from foil_addon.core.geometry.neighbour_list import NeighbourList


def _factor(gaps, normal_z, strength=3.0, free=None, edge=1.0):
    """Vertices on the x axis at ``gaps`` from one obstacle at the origin."""
    x = np.column_stack([gaps, np.zeros(len(gaps)), np.zeros(len(gaps))])
    normals = np.tile([normal_z, 0.0, 0.0], (len(gaps), 1))
    obstacles = np.zeros((1, 3))
    free = np.ones(len(gaps), dtype=bool) if free is None else free
    lists = NeighbourList(cKDTree(obstacles), 32, 0.1)
    return pressure_factor(x, normals, free, lists, obstacles, edge, strength)


def test_foil_resting_on_the_cloud_feels_the_papers_pressure():
    np.testing.assert_allclose(_factor(np.array([0.2, 0.7, 1.0]), 1.0), 1.0)


def test_far_foil_feels_up_to_one_plus_strength_times_the_pressure():
    """The obstacle lies behind the vertex (its outward normal points away from it)."""
    np.testing.assert_allclose(_factor(np.array([1.5, 2.0, 5.0]), 1.0), [2.5, 4.0, 4.0])


def test_an_obstacle_in_front_eases_the_pressure_off():
    """Across a fin the nearest point lies in front of the sheet: the push onto it lessens."""
    np.testing.assert_allclose(_factor(np.array([3.0]), -1.0, strength=0.5), [0.5])


def test_fixed_vertices_and_zero_strength_keep_the_papers_pressure():
    gaps = np.array([3.0, 3.0])
    np.testing.assert_allclose(_factor(gaps, 1.0, free=np.array([False, True])), [1.0, 4.0])
    np.testing.assert_allclose(_factor(gaps, 1.0, strength=0.0), 1.0)


@pytest.fixture(scope="module")
def notch_wraps():
    """The L prism: the foil spans its notch as a web before it sinks in. Sparse (fewer points
    than the coarse level's vertices), so that the coarse level settles fully either way and
    the two runs differ by the attraction alone (contact.level_is_dense)."""
    points = clouds.l_prism(600, seed=1).points
    return points, {a: wrap(points, FoilParams(attraction=a)) for a in (0.0, 3.0)}


def test_attraction_draws_the_web_over_the_notch_closer(notch_wraps):
    points, runs = notch_wraps
    tree = cKDTree(points)
    farthest = {a: float(tree.query(r.vertices)[0].max()) for a, r in runs.items()}
    assert farthest[3.0] < 0.95 * farthest[0.0], farthest


def test_attraction_keeps_every_point_enclosed_and_the_foil_valid(notch_wraps):
    points, runs = notch_wraps
    allowance = 2e-4 * quality.bbox_diagonal(points)
    for r in runs.values():
        assert r.converged
        assert quality.enclosure(r.vertices, r.faces, points, allowance).all()
        assert len(quality.self_intersections(r.vertices, r.faces)) == 0
