"""Memory budget (foil_addon/core/budget.py): a wrap too big for the ceiling is refused before
anything is allocated, with what to change; the estimate bounds what real runs use."""

import tracemalloc

import numpy as np
import pytest

from foil_addon.core import FoilParams, FoilSimulation, budget, wrap
from foil_addon.core.model.levels import SPLIT_GROWTH


def test_two_million_points_are_refused_up_front_saying_how_to_proceed():
    with pytest.raises(ValueError, match=r"decimate the cloud to at most [\d,]+ points") as info:
        budget.check_memory(2_000_000, FoilParams())
    assert "2.0 GiB" in str(info.value) and "2,000,000 points" in str(info.value)
    fits = int(str(info.value).split("at most ")[1].split(" points")[0].replace(",", ""))
    assert budget.check_memory(fits, FoilParams(target_vertices=20_000)).total <= budget.DEFAULT_CEILING


def test_the_ceiling_is_a_keyword_and_the_hint_matches_the_cause():
    with pytest.raises(ValueError, match="lower target_vertices"):
        budget.check_memory(10_000, FoilParams(target_vertices=4_000_000, max_frames=2))
    long_recording = FoilParams(target_vertices=200_000, max_iterations=4000, max_frames=2000)
    assert budget.check_memory(10_000, long_recording, ceiling=100 * budget.GIB).frames == 2001


def test_the_ceiling_set_at_run_time_reaches_the_simulation(monkeypatch):
    """The add-on's preferences set DEFAULT_CEILING after import; FoilSimulation must see it."""
    points = np.random.default_rng(0).normal(size=(2_000, 3))
    FoilSimulation(points, FoilParams(target_vertices=20_000))
    monkeypatch.setattr(budget, "DEFAULT_CEILING", 10 * 2**20)
    with pytest.raises(ValueError, match="10 MiB allowed"):
        FoilSimulation(points, FoilParams(target_vertices=20_000))


def test_a_recording_too_big_for_the_ceiling_keeps_fewer_frames():
    long_recording = FoilParams(target_vertices=200_000, max_iterations=4000, max_frames=2000)
    est = budget.check_memory(10_000, long_recording)
    assert budget.MIN_FITTED_FRAMES <= est.max_frames < 2000 and est.frames <= est.max_frames + 1
    assert est.total <= budget.DEFAULT_CEILING
    # ... and as many as fit: twice as many would not.
    assert budget.estimate(10_000, long_recording.replace(max_frames=2 * est.max_frames)).total \
        > budget.DEFAULT_CEILING
    assert f"at most {est.max_frames} frames" in budget.fitted_note(long_recording, est)
    with_keys = budget.check_memory(10_000, long_recording, shape_keys=True)
    assert with_keys.max_frames < est.max_frames


def test_a_run_whose_recording_was_cut_says_so(monkeypatch):
    monkeypatch.setattr(budget, "BYTES_PER_FRAME_VERTEX", 200_000)   # frames cost a fortune
    points = np.random.default_rng(3).normal(size=(300, 3))
    p = FoilParams(resolution=100, subdivisions=0, max_iterations=200, max_frames=400)
    sim = FoilSimulation(points, p)
    assert budget.MIN_FITTED_FRAMES <= sim.memory.max_frames < 200
    for _ in sim.steps():
        assert len(sim.recorder.frames) <= sim.memory.max_frames + 1
    result = sim.result()
    assert f"recorded at most {sim.memory.max_frames} frames" in result.message


def test_a_long_recording_is_estimated_with_its_stride():
    est = budget.estimate(5000, FoilParams(target_vertices=50_000, max_iterations=1000,
                                           max_frames=1010), shape_keys=True)
    assert 1001 < est.frames <= 1011 and est.stride == 1
    assert 45_000 * SPLIT_GROWTH < est.vertices < 55_000 * SPLIT_GROWTH   # the splits' room too
    assert est.recording == est.frames * est.vertices * (budget.BYTES_PER_FRAME_VERTEX
                                                         + budget.SHAPE_KEY_BYTES_PER_VERTEX)
    assert "one every 1 iteration" in est.describe() and "GiB" in est.describe()


@pytest.mark.parametrize("kw", [dict(resolution=642, subdivisions=1),
                                dict(target_vertices=3000), dict(resolution=500, subdivisions=0)])
def test_the_vertex_count_is_the_simulations_own(kw):
    points = np.random.default_rng(0).normal(size=(3000, 3))
    unsplit = FoilSimulation(points, FoilParams(**kw, epsilon=100.0, split_length=0.0))
    while not unsplit.done:        # every level ends at once
        unsplit.step()
    assert budget.final_vertices(len(points), unsplit.params) == len(unsplit.positions)
    # With splits the estimate leaves them their room, and a real run stays within it.
    sim = FoilSimulation(points, FoilParams(**kw, max_iterations=120))
    while not sim.done:
        sim.step()
    planned = budget.final_vertices(len(points), unsplit.params)
    assert planned <= len(sim.positions) <= budget.final_vertices(len(points), sim.params)
    assert budget.final_vertices(len(points), sim.params) >= SPLIT_GROWTH * planned


def test_the_frame_count_and_stride_bound_the_recorder():
    points = np.random.default_rng(1).normal(size=(500, 3))
    # 60 iterations: before the settle (from iteration 40 on, the step cap shrinking to
    # SETTLE_DECAY of itself each iteration) can meet even this epsilon
    p = FoilParams(resolution=200, subdivisions=0, max_iterations=60, epsilon=1e-12,
                   record_every=3, max_frames=20)
    sim = FoilSimulation(points, p)
    held = 0
    while not sim.done:
        sim.step()
        held = max(held, len(sim.recorder.frames))
    assert sim.iteration == p.max_iterations     # the longest run the estimate allows for
    frames, stride = budget.recorded_frames(p)
    assert held <= frames and sim.recorder.stride == stride


def test_a_real_run_stays_within_its_estimate():
    points = np.random.default_rng(2).normal(size=(20_000, 3))
    p = FoilParams(resolution=3000, subdivisions=0, max_iterations=40, max_frames=41)
    est = budget.estimate(len(points), p)
    tracemalloc.start()
    wrap(points, p)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert est.total / 20 < peak <= est.total, (peak, est)
