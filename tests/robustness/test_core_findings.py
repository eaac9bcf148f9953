"""Minimal reproducers of what the hostile-input suites found in the core's simulation (the core
lead's files), kept as regression tests once fixed. The first: a final level that stalls
(validation fails at the epsilon test) ended with no message, so WrapResult.message said
'running'."""

import numpy as np

from foil_addon.core import FoilParams, wrap


def test_a_stalled_final_level_says_why_it_stopped():
    points = np.random.default_rng(0).normal(size=(4, 3))
    result = wrap(points, FoilParams(
        subdivisions=0, margin=1.0, pressure=2.0, stiffness=3.0, rest_length_ratio=1.125,
        time_step=1.0, integrator="euler", distance_factor_strength=0.0, self_collision=False,
        smoothing=0.0, min_angle=0.0, max_iterations=18, max_frames=2))
    assert result.message != "running"
