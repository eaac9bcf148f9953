"""Minimal reproducers of what the hostile-input suites found in the core's simulation (the core
lead's files), kept as regression tests once fixed. The first: a final level that stalls
(validation fails at the epsilon test) ended with no message, so WrapResult.message said
'running'."""

import numpy as np
import pytest

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry import quality
from robust_strategies import assert_valid_foil, build_cloud, small_params


def test_a_stalled_final_level_says_why_it_stopped():
    points = np.random.default_rng(0).normal(size=(4, 3))
    result = wrap(points, FoilParams(
        subdivisions=0, margin=1.0, pressure=2.0, stiffness=3.0, rest_length_ratio=1.125,
        time_step=1.0, integrator="euler", distance_factor_strength=0.0, self_collision=False,
        smoothing=0.0, min_angle=0.0, max_iterations=18, max_frames=2))
    assert result.message != "running"


LONG_PROFILE_FINDS = [   # found by HYPOTHESIS_PROFILE=long before the per-step enclosure guard
    (dict(shape="collinear", n=880, seed=880, duplicates=0.0, outliers=3, log_scale=1.0,
          offset=0.0, dtype="float32"), None),          # returned a self-intersecting foil
    (dict(shape="sphere", n=4, seed=0, duplicates=0.0, outliers=1, log_scale=1.0, offset=0.0,
          dtype="float64"),
     FoilParams(subdivisions=1, margin=1.9375, pressure=7.75, stiffness=0.25, mass=0.5,
                rest_length_ratio=0.375, integrator="euler", distance_factor_strength=0.0,
                self_collision=False, smoothing=0.0, min_angle=0.0, max_iterations=82,
                max_frames=2)),                         # returned a self-intersecting foil
    (dict(shape="cube", n=676, seed=676, duplicates=0.0, outliers=0, log_scale=5.727668480245072,
          offset=0.0, dtype="float64"), None),          # left 1 of 676 points outside
]


@pytest.mark.parametrize("spec, params", LONG_PROFILE_FINDS, ids=["collinear", "sphere4", "cube"])
def test_long_profile_finds_now_give_a_valid_enclosing_foil(spec, params):
    points = build_cloud(**spec)
    result = wrap(points, params or small_params())
    assert_valid_foil(result, points)
    tolerance = 1e-3 * quality.bbox_diagonal(points)
    assert quality.enclosure(result.vertices, result.faces, points, tolerance).all()
