"""Faults around files and the add-on's life: a file opened, reloaded or saved mid-run, the add-on
disabled mid-run, undo and redo right after a wrap. Each must leave a consistent file (saved and
reloaded), nothing running, the source untouched, and no traceback on the console."""

import bpy
import pytest

import foil_addon
from blfaults import assert_consistent, reload, snapshot
from blhelpers import advance, fake_event, mesh_object, paper_box, probe, run_modal, set_params  # noqa: F401
from foil_addon import job


@pytest.fixture
def no_traceback(capfd):
    yield
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err, out + err


def started(probe, tmp_path):
    """A running wrap of a saved file (so that it can be reverted)."""
    op = probe()
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    advance(op)
    return op, op._job


@pytest.mark.parametrize("load", ["new file", "revert", "open other"])
def test_loading_a_file_mid_run_stops_it_cleanly(probe, tmp_path, no_traceback, load):
    op, run = started(probe, tmp_path)
    source = snapshot(bpy.data.objects["Box"])
    if load == "new file":
        bpy.ops.wm.read_homefile(use_empty=True)
    elif load == "revert":
        bpy.ops.wm.revert_mainfile()
    else:
        bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "scene.blend"))
    assert run.state == "stopped" and "file was loaded" in run.stop_reason and run.timer is None
    assert_consistent({})
    if load != "new file":
        assert snapshot(bpy.data.objects["Box"]) == source


def test_saving_mid_run_writes_the_scene_without_the_preview(probe, tmp_path, no_traceback):
    op, run = started(probe, tmp_path)
    assert "Box_foil (running)" in bpy.data.objects
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "mid.blend"), copy=True)
    assert run.state == "running", "saving does not stop the wrap"
    assert op.modal(bpy.context, fake_event("TIMER")) == {"PASS_THROUGH"}
    assert "Box_foil (running)" in bpy.data.objects, "the preview is drawn again"
    assert run_modal(op) == {"FINISHED"}
    assert_consistent({"Box_foil": "Box"})
    source = snapshot(bpy.data.objects["Box"])
    reload(tmp_path / "mid.blend")
    assert sorted(o.name for o in bpy.data.objects) == ["Box"]
    assert snapshot(bpy.data.objects["Box"]) == source
    assert_consistent({})


def test_a_preview_saved_by_an_autosave_is_removed_on_load(empty_file, tmp_path, no_traceback):
    mesh_object("Box", paper_box())
    stale = mesh_object("Box_foil (running)", paper_box())
    stale[job.PREVIEW_PROP] = True
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "autosave.blend"))
    reload(tmp_path / "autosave.blend")
    assert sorted(o.name for o in bpy.data.objects) == ["Box"]
    assert_consistent({})


def test_disabling_the_addon_mid_run_leaves_nothing_behind(probe, tmp_path, no_traceback):
    op, run = started(probe, tmp_path)
    source = snapshot(bpy.data.objects["Box"])
    foil_addon.unregister()
    try:
        assert run.state == "stopped" and run.timer is None and not job.RUNNING
        assert not [o for o in bpy.data.objects if job.PREVIEW_PROP in o]
        assert not any(h.__module__.startswith("foil_addon")
                       for name in ("load_pre", "save_pre", "load_post", "undo_post", "redo_post")
                       for h in getattr(bpy.app.handlers, name))
    finally:
        foil_addon.register()
    assert op.modal(bpy.context, fake_event("TIMER")) == {"CANCELLED"}
    assert_consistent({})
    assert snapshot(bpy.data.objects["Box"]) == source


def undo_context():
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    return bpy.context.temp_override(window=window, screen=window.screen, area=area)


@pytest.mark.parametrize("path", ["execute", "modal"])
def test_undo_and_redo_right_after_a_wrap(probe, tmp_path, no_traceback, path):
    if path == "execute":
        mesh_object("Box", paper_box())
        set_params(bpy.context.scene, resolution=42, subdivisions=1, max_iterations=400)
    else:
        op = probe()
    source = snapshot(bpy.data.objects["Box"])
    with undo_context():
        bpy.ops.ed.undo_push(message="before the wrap")
        if path == "execute":
            assert bpy.ops.foil.wrap() == {"FINISHED"}
        else:
            assert run_modal(op) == {"FINISHED"}
        bpy.ops.ed.undo_push(message="after the wrap")
        assert_consistent({"Box_foil": "Box"})
        assert bpy.ops.ed.undo() == {"FINISHED"}
        assert_consistent({})
        assert snapshot(bpy.data.objects["Box"]) == source
        assert bpy.ops.ed.redo() == {"FINISHED"}
        assert_consistent({"Box_foil": "Box"})
        assert snapshot(bpy.data.objects["Box"]) == source
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "redone.blend"))
    reload(tmp_path / "redone.blend")
    assert_consistent({"Box_foil": "Box"})
