"""A modal wrap of a 20,000-point cloud never keeps Blender's main thread long (issue 38): the
worker thread steps, each timer tick only copies the newest state into the preview and the panel,
and the foil object is written a few shape keys per tick at the end.

The event loop is played by the test: a TIMER event to the real ``modal`` every
``TIMER_INTERVAL`` (the worker runs in between, as it would while Blender draws), each call timed.
The bound asserted is on the median and the 95th percentile of the ticks (this 2-core machine is
shared: a tick can wait for the GIL while the worker is in a long NumPy call); the longest tick is
printed with them.
"""

import statistics
import time

import bpy
import numpy as np
import pytest

from blhelpers import FOIL_OT_wrap_modal_probe, fake_event, mesh_object, probe  # noqa: F401
from foil_testkit import clouds
from foil_addon.api import playback_indices
from foil_addon.ops_wrap import TIMER_INTERVAL

TICK_BOUND = 0.050   # seconds the main thread may spend in the add-on per tick


@pytest.fixture(scope="module")
def cloud20k():
    # the benchmark's 20k L prism: ~100 iterations over 3 levels, a shape key each to write
    return np.asarray(clouds.l_prism(n=20_000, seed=7).points)


def start_free(probe, points):
    FOIL_OT_wrap_modal_probe.gated = False              # the worker steps at its own pace
    return probe("Cloud", points, resolution=None, subdivisions=None, max_iterations=4000)


def timed_tick(op, event="TIMER"):
    started = time.perf_counter()
    ret = op.modal(bpy.context, fake_event(event))
    return ret, time.perf_counter() - started


def test_main_thread_ticks_stay_short_through_a_20k_wrap(probe, cloud20k):
    op = start_free(probe, cloud20k)
    job = op._job
    status = bpy.context.window_manager.foil_status
    ticks, progress = [], []
    kinds = {"nothing new": [], "preview moved": [], "preview rebuilt": [],
             "writing the foil": []}
    started = time.perf_counter()
    while True:
        faces, shown = job._preview_faces, job._shown
        ret, seconds = timed_tick(op)
        ticks.append(seconds)
        if job._build is not None:
            kinds["writing the foil"].append(seconds)
        elif job._preview_faces is not faces:
            kinds["preview rebuilt"].append(seconds)
        elif job._shown is not shown:
            kinds["preview moved"].append(seconds)
        else:
            kinds["nothing new"].append(seconds)
        if ret != {"PASS_THROUGH"}:
            break
        progress.append(status.progress)
        time.sleep(TIMER_INTERVAL)
    wall = time.perf_counter() - started
    ms = np.array(ticks) * 1e3
    print(f"\n20k wrap, modal: {len(ticks)} ticks in {wall:.1f} s, {job.sim.iteration} iterations, "
          f"{job.sim.level_index + 1} levels; main thread per tick: median {np.median(ms):.1f} ms, "
          f"p95 {np.percentile(ms, 95):.1f} ms, max {ms.max():.1f} ms")
    for kind, times in kinds.items():
        print(f"  {kind}: {len(times)} ticks, max {1e3 * max(times, default=0):.1f} ms")
    assert ret == {"FINISHED"} and "Cloud_foil" in bpy.data.objects
    foil = bpy.data.objects["Cloud_foil"]
    # a shape key (beside the Basis) for each iteration recorded: every one, from 0 to the last
    recorded = playback_indices(job.sim.recorder.stats["iteration"])
    assert len(foil.data.shape_keys.key_blocks) == len(recorded) + 1 == job.sim.iteration + 2
    assert statistics.median(ticks) <= TICK_BOUND
    assert np.percentile(ticks, 95) <= TICK_BOUND
    assert status.progress == 1.0 and max(progress) < 1.0
    assert all(b >= a for a, b in zip(progress, progress[1:]))


@pytest.mark.parametrize("on_cancel", ["DISCARD", "KEEP"])
def test_escape_returns_within_the_tick_on_a_20k_wrap(probe, cloud20k, on_cancel):
    """Esc is answered on its own event, whatever step the worker is in. With Keep, the step
    in flight ends and the foil so far is written on the next ticks, each of them short too."""
    op = start_free(probe, cloud20k)
    bpy.context.scene.foil.on_cancel = on_cancel
    job = op._job
    while job.sim.level_index == 0 or job.sim.iteration < 3:   # well into a step of the run
        assert timed_tick(op)[0] == {"PASS_THROUGH"}
        time.sleep(TIMER_INTERVAL)
    at = job.sim.iteration
    ret, seconds = timed_tick(op, "ESC")
    print(f"\nEsc ({on_cancel}) at iteration {at} of a 20k wrap: returned in "
          f"{seconds * 1e3:.1f} ms")
    assert seconds <= TICK_BOUND
    if on_cancel == "DISCARD":
        assert ret == {"CANCELLED"}
        assert [o.name for o in bpy.data.objects] == ["Cloud"]
    else:
        assert ret == {"RUNNING_MODAL"}
        ticks, started = [], time.perf_counter()
        while (ret := timed_tick(op))[0] == {"PASS_THROUGH"}:
            ticks.append(ret[1])
            time.sleep(TIMER_INTERVAL)
        ticks.append(ret[1])
        print(f"  the foil so far in {time.perf_counter() - started:.1f} s, {len(ticks)} ticks, "
              f"median {1e3 * statistics.median(ticks):.1f} ms, max {1e3 * max(ticks):.1f} ms")
        assert ret[0] == {"FINISHED"} and statistics.median(ticks) <= TICK_BOUND
        foil = bpy.data.objects["Cloud_foil"]
        # the step in flight at Esc ends (and, if one ended just then, the next one started)
        assert at <= foil["foil_iterations"] <= at + 2 and not foil["foil_converged"]
    job.thread.join(30.0)
    assert not job.thread.is_alive(), "the worker ends after the step it was in"
