"""Clouds a new user meets: repeated points, near-duplicates, a lone cluster, points on a line.
Each gives a foil like its distinct points, or a ValueError that names the real problem, and
never a warning (every test turns warnings into errors)."""

import math
import warnings
from dataclasses import fields

import numpy as np
import pytest

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry.intersect import self_intersections
from foil_addon.core.geometry.quality import enclosure
from foil_addon.core.model.cloud import MERGE_DISTANCE, Cloud, validate_points
from foil_addon.core.model.levels import resolve_params

FIVE = np.array([[0.1, 0.2, 0.9], [0.8, 0.1, 0.3], [0.5, 0.9, 0.1], [0.2, 0.7, 0.2],
                 [0.6, 0.5, 0.8]])


@pytest.fixture(autouse=True)
def warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def _cloud(points):
    return Cloud.from_points(validate_points(points))


def _assert_finite_defaults(cloud):
    resolved = resolve_params(FoilParams(), cloud)
    for f in fields(resolved):
        value = getattr(resolved, f.name)
        if isinstance(value, float):
            assert math.isfinite(value), f.name
    assert resolved.snapping_tolerance > 0 and resolved.contact_thickness > 0


def test_repeated_points_are_the_cloud_of_their_distinct_points():
    repeated = _cloud(np.repeat(FIVE, 200, axis=0))
    distinct = _cloud(FIVE)
    assert np.array_equal(repeated.points, distinct.points)
    assert repeated.spacing == distinct.spacing > 0
    # Each point comes from the first row of its run; every row joins its run's point.
    assert np.array_equal(repeated.source, distinct.to_input_rows(np.arange(5)) * 200)
    assert np.array_equal(repeated.merged_into, np.repeat(repeated.merged_into[::200], 200))
    assert np.array_equal(repeated.to_input_rows(repeated.merged_into[::200]), np.arange(5) * 200)
    _assert_finite_defaults(repeated)


def test_repeated_points_wrap_into_a_valid_foil():
    points = np.repeat(FIVE, 200, axis=0)
    result = wrap(points, FoilParams(target_vertices=642))
    assert result.converged, result.message
    assert len(self_intersections(result.vertices, result.faces)) == 0
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    assert enclosure(result.vertices, result.faces, points, 1e-4 * diagonal).all()
    snapped = result.snapped_point[result.snapped_point >= 0]
    assert len(snapped) and np.isin(snapped, np.arange(5) * 200).all()  # rows of the input
    assert result.unguarded.shape == (len(points),)


def test_near_duplicates_merge_far_ones_stay():
    rng = np.random.default_rng(0)
    base = rng.random((50, 3))
    jitter = base + rng.normal(scale=1e-9, size=base.shape)         # far below MERGE_DISTANCE
    assert len(_cloud(np.vstack([base, jitter])).points) == 50
    apart = base + 20 * MERGE_DISTANCE                               # 20x it: distinct points
    assert len(_cloud(np.vstack([base, apart])).points) == 100


def test_many_coinciding_points_merge_without_a_pair_explosion():
    """A million returns on four spots (jittered below the merge distance): the grid keeps the
    pair search to one point per cell."""
    rng = np.random.default_rng(1)
    spots = np.eye(4, 3) + [0.0, 0.0, 0.1]
    points = np.repeat(spots, 250_000, axis=0) + rng.normal(scale=1e-9, size=(1_000_000, 3))
    cloud = _cloud(points)
    assert len(cloud.points) == 4
    _assert_finite_defaults(cloud)


def test_a_cluster_and_a_few_far_points_give_finite_defaults():
    rng = np.random.default_rng(2)
    points = np.vstack([rng.normal(scale=1e-3, size=(1000, 3)), np.eye(3)])
    cloud = _cloud(points)
    assert len(cloud.points) == 1003
    _assert_finite_defaults(cloud)


def test_fewer_than_four_points_after_merging_is_refused():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1e-9, 1e-9]])
    with pytest.raises(ValueError, match="only 3 distinct point.*count as one"):
        _cloud(points)


def test_points_on_a_line_are_refused_with_the_reason():
    points = np.outer(np.linspace(0, 1, 50), [1, 2, 3])
    with pytest.raises(ValueError, match="lie on one line"):
        wrap(points)
