"""Faults during a modal wrap: cancel at every stage, the source deleted or changed, two wraps at
once. Each must leave a consistent file (saved and reloaded), nothing running, the source
untouched, and no traceback on the console."""

import time

import bpy
import pytest

from blfaults import assert_consistent, reload, snapshot
from blhelpers import advance, fake_event, paper_box, probe, run_modal  # noqa: F401 (probe is a fixture)


def tick(op, times: int = 1):
    """One step of the (gated) worker and a timer tick that shows it, ``times`` times."""
    for _ in range(times):
        assert advance(op) == {"PASS_THROUGH"}


def reach(op, stage: str) -> None:
    if stage == "running":
        tick(op, 2)
    elif stage == "next level":  # the coarse level has ended: the foil was subdivided
        while op._job.sim.level_index == 0:
            tick(op)


@pytest.fixture
def no_traceback(capfd):
    yield
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err, out + err


@pytest.mark.parametrize("stage", ["started", "running", "next level"])
@pytest.mark.parametrize("how", ["ESC", "panel cancel", "blender cancel"])
@pytest.mark.parametrize("on_cancel", ["KEEP", "DISCARD"])
def test_cancel_at_every_stage(probe, tmp_path, no_traceback, stage, how, on_cancel):
    op = probe()
    bpy.context.scene.foil.on_cancel = on_cancel
    source = snapshot(bpy.data.objects["Box"])
    reach(op, stage)
    if how == "blender cancel":  # what Blender calls when it ends the modal run itself
        op.cancel(bpy.context)
        kept = False
    else:
        kept = on_cancel == "KEEP" and op._job.sim.iteration > 0
        if how == "panel cancel":   # acted on at the next event
            assert bpy.ops.foil.cancel_wrap() == {"FINISHED"}
        event = fake_event("ESC" if how == "ESC" else "TIMER")
        assert op.modal(bpy.context, event) == ({"RUNNING_MODAL"} if kept else {"CANCELLED"})
        if kept:   # the foil so far is written on the next ticks
            assert run_modal(op) == {"FINISHED"}
    assert op._job.timer is None
    expected = {"Box_foil": "Box"} if kept else {}
    assert_consistent(expected)
    assert snapshot(bpy.data.objects["Box"]) == source
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "after.blend"))
    reload(tmp_path / "after.blend")
    assert_consistent(expected)
    assert snapshot(bpy.data.objects["Box"]) == source


def test_source_data_changed_mid_run_is_left_as_the_user_made_it(probe, no_traceback):
    op = probe()
    tick(op)
    src = bpy.data.objects["Box"]
    src.data.vertices[0].co = (5.0, 5.0, 5.0)        # the user edits the cloud mid-run
    src.location = (1.0, 2.0, 3.0)
    edited = snapshot(src)
    assert run_modal(op) == {"FINISHED"}              # the wrap goes on with the points it read
    assert snapshot(src) == edited, "the wrap never writes to its source"
    assert_consistent({"Box_foil": "Box"})


def test_source_mesh_swapped_mid_run(probe, no_traceback):
    op = probe()
    tick(op)
    src = bpy.data.objects["Box"]
    old = src.data
    src.data = bpy.data.meshes.new("Other")
    bpy.data.meshes.remove(old)
    assert run_modal(op) == {"FINISHED"}
    assert len(src.data.vertices) == 0 and src.data.name == "Other"
    assert_consistent({"Box_foil": "Box"})


def test_source_deleted_mid_run_adds_nothing(probe, tmp_path, no_traceback):
    op = probe()
    tick(op)
    bpy.data.objects.remove(bpy.data.objects["Box"])
    bpy.data.meshes.remove(bpy.data.meshes["Box"])
    assert op.modal(bpy.context, fake_event("TIMER")) == {"CANCELLED"}
    assert_consistent({})
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "after.blend"))
    reload(tmp_path / "after.blend")
    assert_consistent({})


def test_two_wraps_at_once_on_two_sources(probe, tmp_path, no_traceback):
    first = probe("A", paper_box(1.0))
    second = probe("B", paper_box(2.0) + 10.0)
    sources = {name: snapshot(bpy.data.objects[name]) for name in "AB"}
    results = {}
    first._job.gate.open()
    second._job.gate.open()
    for _ in range(20000):
        for name, op in (("A", first), ("B", second)):
            if name not in results:
                ret = op.modal(bpy.context, fake_event("TIMER"))
                if ret != {"PASS_THROUGH"}:
                    results[name] = ret
        if len(results) == 2:
            break
        time.sleep(0.002)
    assert results == {"A": {"FINISHED"}, "B": {"FINISHED"}}
    assert_consistent({"A_foil": "A", "B_foil": "B"})
    assert bpy.data.objects["B_foil"].bound_box[0][0] > 5.0, "each foil wraps its own source"
    assert {name: snapshot(bpy.data.objects[name]) for name in "AB"} == sources
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "two.blend"))
    reload(tmp_path / "two.blend")
    assert_consistent({"A_foil": "A", "B_foil": "B"})
