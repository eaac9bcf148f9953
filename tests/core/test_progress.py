"""The progress estimate (foil_addon/core/progress.py): never backwards, 100% exactly at the end,
an ETA that prices the levels still to come."""

import numpy as np
import pytest

from foil_addon.core import FoilParams, FoilSimulation
from foil_addon.core.model.levels import Plan
from foil_testkit import clouds
from foil_addon.core.progress import (BEFORE_END, ProgressEstimate, TYPICAL_AFLOAT,
                                      TYPICAL_RESTING)
from foil_addon.core.simulation import StepInfo

PLAN = Plan(resolution=1000, subdivisions=2, target_vertices=16000)  # 1000, 3994, 15970 vertices
AFLOAT_POINTS = 20000   # more than contact.FLOAT_POINTS_PER_VERTEX per vertex of PLAN's level 1


def info(iteration, level, n_vertices, done=False):
    return StepInfo(iteration, level, 0.0, 0, n_vertices, False, done)


def feed(est, levels, seconds_per_vertex=1e-5, max_iterations=None):
    """Steps of ``levels`` [(iterations, vertices), ...]; returns (fractions, etas) per step."""
    fractions, etas, iteration = [], [], 0
    last = len(levels) - 1
    for level, (count, vertices) in enumerate(levels):
        for k in range(count):
            iteration += 1
            ends = k == count - 1
            done = (ends and level == last) or iteration == max_iterations
            shown = level + 1 if ends and level < last else level  # the step that subdivides
            n = levels[shown][1]
            est.update(info(iteration, shown, n, done), seconds_per_vertex * vertices)
            fractions.append(est.fraction)
            etas.append(est.eta)
            if done:
                return fractions, etas
    return fractions, etas


@pytest.mark.parametrize("finest", [5, TYPICAL_RESTING[0], 4 * TYPICAL_RESTING[0]])
def test_never_backwards_and_full_exactly_at_the_end(finest):
    est = ProgressEstimate(PLAN, max_iterations=4000)
    fractions, _ = feed(est, [(40, 1000), (120, 3994), (finest, 15970)])
    assert all(b >= a for a, b in zip(fractions, fractions[1:]))
    assert fractions[-1] == 1.0
    assert max(fractions[:-1]) <= BEFORE_END


def test_typical_run_moves_evenly_through_the_time():
    """Where each level takes its typical count, the fraction tracks the share of time spent."""
    est = ProgressEstimate(PLAN, max_iterations=4000, n_points=AFLOAT_POINTS)
    levels = [(TYPICAL_AFLOAT[2], 1000), (TYPICAL_AFLOAT[1], 3994), (TYPICAL_AFLOAT[0], 15970)]
    fractions, _ = feed(est, levels, seconds_per_vertex=1e-5)
    times = np.concatenate([[v] * n for n, v in levels]).astype(float)
    share = np.cumsum(times) / times.sum()
    # the coarse levels cost less than linearly more (the exponent), so the estimate leads the
    # time slightly early on; from the finest level on it is within a few percent
    finest = len(times) - TYPICAL_AFLOAT[0]
    assert np.abs(np.array(fractions[finest:-1]) - share[finest:-1]).max() < 0.1


def test_a_run_whose_coarse_levels_float_expects_a_shorter_finest_level():
    """Over a dense cloud the coarse levels float and land, and the finest level starts close to
    the points: its typical count is TYPICAL_AFLOAT's; without the cloud's size, or over a sparse
    cloud, TYPICAL_RESTING's."""
    assert TYPICAL_AFLOAT[0] < TYPICAL_RESTING[0]
    for n_points, table in ((None, TYPICAL_RESTING), (2000, TYPICAL_RESTING),
                            (AFLOAT_POINTS, TYPICAL_AFLOAT)):
        est = ProgressEstimate(PLAN, 4000, n_points)
        assert [est.typical(level) for level in range(3)] == [table[min(2, len(table) - 1)],
                                                              table[1], table[0]]


def test_eta_prices_the_finer_levels_higher():
    """After a few coarse steps the ETA already counts the finer levels' dearer iterations."""
    est = ProgressEstimate(PLAN, max_iterations=4000)
    for i in range(1, 4):
        est.update(info(i, 0, 1000), 0.01)
    coarse_only = 0.01 * sum(est.remaining_iterations())
    assert est.eta > 2 * coarse_only
    assert est.fraction < 0.1


def test_max_iterations_bounds_what_is_left():
    est = ProgressEstimate(PLAN, max_iterations=30)
    for i in range(1, 11):
        est.update(info(i, 0, 1000), 0.01)
    assert sum(est.remaining_iterations()) == 20
    fractions, _ = feed(ProgressEstimate(PLAN, 30), [(40, 1000), (1, 3994), (1, 15970)],
                        max_iterations=30)
    assert len(fractions) == 30 and fractions[-1] == 1.0


def test_a_real_wrap():
    """The estimate fed by a real run of the paper's box: monotonic, done at the last step."""
    sim = FoilSimulation(clouds.paper_box().points,
                         FoilParams(resolution=42, subdivisions=1, max_iterations=400))
    est = ProgressEstimate(sim.plan, sim.params.max_iterations, len(sim.cloud.points))
    seen = []
    for step in sim.steps():
        est.update(step, 0.001 * step.n_vertices)
        seen.append(est.fraction)
    assert seen[-1] == 1.0 and max(seen[:-1]) < 1.0
    assert all(b >= a for a, b in zip(seen, seen[1:]))
    assert est.levels == sim.level_index + 1
