"""Representatives answer for the points near them while a level floats: fewer point tests, the
same foil."""

import numpy as np
from scipy.spatial import cKDTree

from foil_addon.core import FoilParams, FoilSimulation
from foil_addon.core.guards import cover
from foil_addon.core.guards.containment import Containment
from foil_testkit import clouds


def test_every_point_is_given_its_nearest_representative():
    points = np.asarray(clouds.torus(3000))
    found = cover.cube_cover(points, 0.3)
    assert found is not None
    reps = np.unique(found.rep)
    assert len(reps) < cover.WORTH_IT * len(points)
    assert (found.rep[reps] == reps).all()                  # a representative is its own
    np.testing.assert_allclose(found.gap, np.linalg.norm(points - points[found.rep], axis=1))
    nearest, _ = cKDTree(points[reps]).query(points)
    np.testing.assert_allclose(found.gap, nearest)          # and no other is nearer
    cells = np.floor((points[reps] - points.min(axis=0)) / 0.3)
    assert len(np.unique(cells, axis=0)) == len(reps)       # one a cube


def test_cubes_smaller_than_the_spacing_make_no_cover():
    assert cover.cube_cover(np.asarray(clouds.torus(3000)), 1e-4) is None


def _first_level(monkeypatch, covered):
    """The foil after the first (floating) level of a 2k L prism, and the points tested."""
    tested = [0]
    test = Containment._test

    def counted(self, x, ids, folded=None):
        tested[0] += len(ids)
        return test(self, x, ids, folded)

    monkeypatch.setattr(Containment, "_test", counted)
    if not covered:
        monkeypatch.setattr(Containment, "use_cover", lambda self, on: None)
    sim = FoilSimulation(clouds.l_prism(2000), FoilParams(resolution=160, subdivisions=1))
    assert sim._floating_level and (sim.containment.cover is not None) == covered
    for info in sim.steps():
        if info.level > 0:
            break
    return sim.x.copy(), tested[0]


def test_a_floating_level_moves_the_same_with_and_without_the_cover(monkeypatch):
    """A point read from its representative lies deeper than the allowance, so no guard verdict
    changes: the foil is the same to the last bit, after fewer point tests."""
    with monkeypatch.context() as m:
        plain, plain_tests = _first_level(m, covered=False)
    with monkeypatch.context() as m:
        covered, covered_tests = _first_level(m, covered=True)
    np.testing.assert_array_equal(covered, plain)
    assert covered_tests < 0.8 * plain_tests, (covered_tests, plain_tests)
