"""The interactive (modal) path, driven with synthetic events.

Under the bpy module there are no window events, so ``INVOKE_DEFAULT`` runs ``execute``. The
``probe`` fixture (blhelpers) registers a subclass of the real operator that calls the real
``invoke`` from ``execute`` and keeps the running instance, on which the test then calls the real
``modal`` with fake TIMER and ESC events, as Blender's event loop would.
"""

import bpy
import pytest

from blhelpers import fake_event, probe  # noqa: F401 (probe is a fixture)
import foil_addon
from foil_addon import job


def objects():
    return sorted(o.name for o in bpy.data.objects)


def test_modal_steps_shows_progress_and_finishes(probe):
    op = probe()
    run = op._job
    assert run.timer is not None and run in job.RUNNING
    status = bpy.context.window_manager.foil_status
    assert op.modal(bpy.context, fake_event("MOUSEMOVE", "NOTHING")) == {"PASS_THROUGH"}
    assert run.sim.iteration == 0  # only timer ticks step the simulation
    assert op.modal(bpy.context, fake_event("TIMER")) == {"PASS_THROUGH"}
    assert run.sim.iteration >= 1
    assert status.running and "iteration" in status.text and "ETA" in status.text
    assert "max displacement" in status.text and "fixed" in status.text
    preview = bpy.data.objects.get("Box_foil (running)")
    assert preview is not None and len(preview.data.vertices) == len(run.sim.positions)
    for _ in range(2000):
        ret = op.modal(bpy.context, fake_event("TIMER"))
        if ret != {"PASS_THROUGH"}:
            break
    assert ret == {"FINISHED"}
    assert objects() == ["Box", "Box_foil"], "the preview is replaced by exactly one foil"
    assert run.timer is None and run not in job.RUNNING and not status.running
    foil = bpy.data.objects["Box_foil"]
    assert len(foil.data.vertices) == len(run.sim.positions)  # rebuilt after the subdivision
    assert foil.data.shape_keys is not None
    assert any("Box_foil" in m for _k, m in op._messages), op._messages


def test_escape_keeps_frames_so_far(probe):
    op = probe()
    bpy.context.scene.foil.on_cancel = "KEEP"
    for _ in range(3):
        op.modal(bpy.context, fake_event("TIMER"))
    iteration = op._job.sim.iteration
    assert op.modal(bpy.context, fake_event("ESC")) == {"FINISHED"}
    assert objects() == ["Box", "Box_foil"]
    foil = bpy.data.objects["Box_foil"]
    assert foil["foil_iterations"] == iteration and not foil["foil_converged"]
    assert foil.data.shape_keys is not None
    assert op._job.timer is None
    assert any("cancelled" in m for k, m in op._messages if k == "WARNING")


def test_escape_discards(probe):
    op = probe()
    bpy.context.scene.foil.on_cancel = "DISCARD"
    op.modal(bpy.context, fake_event("TIMER"))
    assert op.modal(bpy.context, fake_event("RIGHTMOUSE")) == {"CANCELLED"}
    assert objects() == ["Box"] and not [m for m in bpy.data.meshes if m.users == 0]
    assert op._job.timer is None and not bpy.context.window_manager.foil_status.running


def test_cancel_removes_timer(probe):
    op = probe()
    op.modal(bpy.context, fake_event("TIMER"))
    op.cancel(bpy.context)
    assert op._job.timer is None and op._job.state == "stopped"
    assert objects() == ["Box"]


@pytest.mark.parametrize("change", ["delete", "rename"])
def test_source_deleted_or_renamed_mid_run(probe, change):
    op = probe()
    op.modal(bpy.context, fake_event("TIMER"))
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
    op.modal(bpy.context, fake_event("TIMER"))
    run = op._job
    bpy.ops.wm.read_homefile(use_empty=True)  # load_pre handler, then Blender frees the handler
    assert run.state == "stopped" and "file was loaded" in run.stop_reason
    assert run.timer is None and run not in job.RUNNING


def test_disabling_the_addon_stops_the_wrap(probe):
    op = probe()
    op.modal(bpy.context, fake_event("TIMER"))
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
