"""The interactive (modal) path, driven with synthetic events.

Under the bpy module there are no window events, so ``INVOKE_DEFAULT`` runs ``execute``. The
``probe`` fixture (blhelpers) registers a subclass of the real operator that calls the real
``invoke`` from ``execute`` and keeps the running instance, on which the test then calls the real
``modal`` with fake TIMER and ESC events, as Blender's event loop would. The worker thread steps
only as ``advance`` allows (``blhelpers.StepGate``), so what a tick shows is known.
"""

import bpy
import pytest

from blhelpers import advance, fake_event, probe, run_modal  # noqa: F401 (probe is a fixture)
import foil_addon
from foil_addon import job
from foil_addon.ops_wrap import FOIL_OT_wrap


def objects():
    return sorted(o.name for o in bpy.data.objects)


def test_modal_steps_shows_progress_and_finishes(probe):
    op = probe()
    run = op._job
    assert run.timer is not None and run in job.RUNNING and run.thread.is_alive()
    status = bpy.context.window_manager.foil_status
    assert op.modal(bpy.context, fake_event("MOUSEMOVE", "NOTHING")) == {"PASS_THROUGH"}
    assert advance(op) == {"PASS_THROUGH"}
    assert run.sim.iteration == 1
    assert status.running and "iteration 1," in status.text and "ETA" in status.text
    assert "max displacement" in status.text and "fixed" in status.text
    preview = bpy.data.objects.get("Box_foil (running)")
    assert preview is not None and len(preview.data.vertices) == len(run.sim.positions)
    progress = [status.progress]
    while (ret := advance(op)) == {"PASS_THROUGH"}:
        progress.append(status.progress)
    assert ret == {"FINISHED"}
    assert objects() == ["Box", "Box_foil"], "the preview is replaced by exactly one foil"
    assert run.timer is None and run not in job.RUNNING and not status.running
    assert not run.thread.is_alive() and run.thread.daemon
    assert status.progress == 1.0 and max(progress) < 1.0, "100% exactly at the end"
    assert all(b >= a for a, b in zip(progress, progress[1:])), "never backwards"
    foil = bpy.data.objects["Box_foil"]
    assert len(foil.data.vertices) == len(run.sim.positions)  # rebuilt after the subdivision
    assert foil.data.shape_keys is not None
    assert any("Box_foil" in m for _k, m in op._messages), op._messages


@pytest.mark.parametrize("kind", ["RIGHTMOUSE", "LEFTMOUSE", "A", "Z", "WHEELUPMOUSE", "RET"])
def test_other_events_pass_through_and_the_wrap_goes_on(probe, kind):
    """Only Esc stops a wrap: a right-click for a context menu must not end it (issue 39, bug 3)."""
    op = probe()
    advance(op)
    for value in ("PRESS", "RELEASE"):
        assert op.modal(bpy.context, fake_event(kind, value)) == {"PASS_THROUGH"}
    assert op._job.state == "running" and advance(op) == {"PASS_THROUGH"}
    assert op._job.sim.iteration == 2
    assert run_modal(op) == {"FINISHED"}


def test_escape_keeps_frames_so_far(probe):
    op = probe()
    bpy.context.scene.foil.on_cancel = "KEEP"
    advance(op, 3)
    assert op.modal(bpy.context, fake_event("ESC")) == {"RUNNING_MODAL"}
    assert "cancelled" in bpy.context.window_manager.foil_status.text
    assert op._job.stepper.stopping
    assert run_modal(op) == {"FINISHED"}
    assert objects() == ["Box", "Box_foil"]
    foil = bpy.data.objects["Box_foil"]
    # the step the worker was in at Esc (here: waiting at the test's gate) completes; no other
    assert foil["foil_iterations"] == 4 == op._job.sim.iteration and not foil["foil_converged"]
    assert foil.data.shape_keys is not None
    assert op._job.timer is None and bpy.context.window_manager.foil_status.progress == 1.0
    assert any("cancelled" in m for k, m in op._messages if k == "WARNING")


def test_second_escape_while_keeping_discards(probe):
    op = probe()
    bpy.context.scene.foil.on_cancel = "KEEP"
    advance(op, 2)
    assert op.modal(bpy.context, fake_event("ESC")) == {"RUNNING_MODAL"}
    assert op.modal(bpy.context, fake_event("ESC")) == {"CANCELLED"}
    assert objects() == ["Box"] and op._job.timer is None


def test_escape_discards_at_once(probe):
    """Esc returns on the event itself, while the worker is still in its step (the gate holds
    it there): nothing waits for the step to end."""
    op = probe()
    bpy.context.scene.foil.on_cancel = "DISCARD"
    advance(op)
    assert op._job.gate.waiting.is_set()
    assert op.modal(bpy.context, fake_event("ESC")) == {"CANCELLED"}
    assert objects() == ["Box"] and not [m for m in bpy.data.meshes if m.users == 0]
    assert op._job.timer is None and not bpy.context.window_manager.foil_status.running
    op._job.gate.open()
    op._job.thread.join(10.0)
    assert not op._job.thread.is_alive() and op._job.stepper.result is None
    assert op._job.sim.iteration == 2, "the step under way ends; no other starts"


@pytest.mark.parametrize("on_cancel", ["KEEP", "DISCARD"])
def test_the_panel_cancel_button_stops_the_wrap(probe, on_cancel):
    op = probe()
    bpy.context.scene.foil.on_cancel = on_cancel
    advance(op)
    assert bpy.ops.foil.cancel_wrap() == {"FINISHED"}
    ret = op.modal(bpy.context, fake_event("TIMER"))   # the next event acts on it
    if on_cancel == "DISCARD":
        assert ret == {"CANCELLED"} and objects() == ["Box"]
    else:
        assert ret == {"RUNNING_MODAL"} and run_modal(op) == {"FINISHED"}
        assert objects() == ["Box", "Box_foil"]
    assert not bpy.ops.foil.cancel_wrap.poll(), "nothing left to cancel"


def test_redo_cannot_rerun_a_wrap():
    """Adjust Last Operation and Repeat Last would run execute(): a whole wrap, no progress, no
    Esc (issue 39, bug 4). Without REGISTER Blender offers neither; undo still works."""
    assert "REGISTER" not in FOIL_OT_wrap.bl_options and "UNDO" in FOIL_OT_wrap.bl_options


def test_cancel_removes_timer(probe):
    op = probe()
    advance(op)
    op.cancel(bpy.context)
    assert op._job.timer is None and op._job.state == "stopped"
    assert objects() == ["Box"]


@pytest.mark.parametrize("change", ["delete", "rename"])
def test_source_deleted_or_renamed_mid_run(probe, change):
    op = probe()
    advance(op)
    src = bpy.data.objects["Box"]
    if change == "delete":
        bpy.data.objects.remove(src)
    else:
        src.name = "Crate"
    assert op.modal(bpy.context, fake_event("TIMER")) == {"CANCELLED"}
    assert not [o for o in bpy.data.objects if o.name.startswith("Box_foil")]
    assert op._job.timer is None
    errors = [m for k, m in op._messages if k == "ERROR"]
    assert errors and "deleted or renamed" in errors[0]


def test_file_load_stops_the_wrap(probe):
    op = probe()
    advance(op)
    run = op._job
    bpy.ops.wm.read_homefile(use_empty=True)  # load_pre handler, then Blender frees the handler
    assert run.state == "stopped" and "file was loaded" in run.stop_reason
    assert run.timer is None and run not in job.RUNNING


def test_disabling_the_addon_stops_the_wrap(probe):
    op = probe()
    advance(op)
    run = op._job
    foil_addon.unregister()
    try:
        assert run.state == "stopped" and "disabled" in run.stop_reason
        assert run.timer is None and "Box_foil (running)" not in bpy.data.objects
    finally:
        foil_addon.register()
    assert op.modal(bpy.context, fake_event("TIMER")) == {"CANCELLED"}


def test_bad_input_in_invoke_reports(probe):
    with pytest.raises(RuntimeError, match="No object to wrap"):
        bpy.ops.foil.wrap_modal_probe()
    assert not job.RUNNING


def test_a_step_failing_in_the_worker_is_reported_on_the_main_thread(probe):
    op = probe()
    advance(op)

    def boom():
        raise FloatingPointError("the step blew up")

    op._job.gate._step = boom
    assert advance(op) == {"CANCELLED"}
    errors = [m for k, m in op._messages if k == "ERROR"]
    assert errors == ["Foil: the simulation failed: the step blew up"]
    assert objects() == ["Box"] and op._job.timer is None and not job.RUNNING


@pytest.mark.parametrize("path", ["modal", "execute"])
def test_writing_the_foil_failing_midway_leaves_nothing(probe, monkeypatch, path):
    from foil_addon import meshio
    real = meshio.shape_key_steps

    def fails_midway(*args, **kwargs):
        for done in real(*args, **kwargs):
            if done == 3:
                raise MemoryError("no room for a shape key")
            yield done

    monkeypatch.setattr(meshio, "shape_key_steps", fails_midway)
    if path == "modal":
        op = probe()
        assert run_modal(op) == {"CANCELLED"}
        assert [m for k, m in op._messages if k == "ERROR"] == [
            "Foil: could not create the foil object: no room for a shape key"]
    else:
        from blhelpers import MODAL_SMALL, mesh_object, paper_box, set_params
        mesh_object("Box", paper_box())
        set_params(bpy.context.scene, **MODAL_SMALL)
        with pytest.raises(RuntimeError, match="could not create the foil object: no room"):
            bpy.ops.foil.wrap(source="Box")
    assert objects() == ["Box"], "no half-built foil, no preview"
    assert [m.name for m in bpy.data.meshes if m.users == 0] == []
    assert not job.RUNNING


def test_the_foil_is_written_a_slice_per_tick_past_the_budget(probe, monkeypatch):
    """With no time left in a tick, each tick writes one slice (the mesh, a shape key, ...): the
    writing of a big foil is spread over as many ticks as it needs (test_bl_responsive.py)."""
    from foil_addon import ops_wrap
    monkeypatch.setattr(ops_wrap, "TICK_BUDGET", 0.0)
    op = probe()
    op._job.gate.open()
    while not op._job.building:
        assert op.modal(bpy.context, fake_event("TIMER")) == {"PASS_THROUGH"}
    ticks, progress = 1, [bpy.context.window_manager.foil_status.progress]
    while (ret := op.modal(bpy.context, fake_event("TIMER"))) == {"PASS_THROUGH"}:
        ticks += 1
        progress.append(bpy.context.window_manager.foil_status.progress)
    assert ret == {"FINISHED"}
    keys = len(bpy.data.objects["Box_foil"].data.shape_keys.key_blocks)
    assert ticks >= keys > 10
    assert all(b >= a for a, b in zip(progress, progress[1:])) and max(progress) < 1.0
