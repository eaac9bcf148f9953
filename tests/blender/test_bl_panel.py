"""The sidebar panels draw without errors and only reference properties and operators that exist.

Panels cannot be instantiated outside a UI, so ``draw`` is called with a stand-in for ``self``
whose ``layout`` records every call and checks each property and operator it is given.
"""

import bpy
import pytest

from blhelpers import mesh_object, paper_box
from foil_addon import job, panel


class Layout:
    def __init__(self, log):
        self.log = log

    def __getattr__(self, name):  # row(), column(), box(), split() ... give sub-layouts
        if name in ("row", "column", "box", "split", "grid_flow", "column_flow"):
            return lambda *a, **k: Layout(self.log)
        raise AttributeError(name)

    def __setattr__(self, name, value):  # scale_y, enabled, active, use_property_split ...
        object.__setattr__(self, name, value)

    def prop(self, data, name, **kwargs):
        assert name in data.bl_rna.properties, f"no property {name!r} on {data}"
        self.log.append(("prop", name))

    def operator(self, idname, **kwargs):
        module, op = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), op), idname
        self.log.append(("operator", idname))
        return type("OperatorProperties", (), {})()  # the caller may set properties on it

    def menu(self, idname, **kwargs):
        assert hasattr(bpy.types, idname), idname
        self.log.append(("menu", idname))

    def operator_menu_enum(self, idname, prop, **kwargs):
        self.operator(idname)

    def separator(self, **kwargs):
        pass

    def label(self, text="", **kwargs):
        self.log.append(("label", text))

    def progress(self, **kwargs):
        self.log.append(("progress", kwargs.get("factor")))


@pytest.mark.parametrize("running", [False, True])
def test_all_panels_draw(empty_file, running):
    mesh_object("Box", paper_box())
    status = bpy.context.window_manager.foil_status
    status.running, status.progress, status.text = running, 0.4, "Foil: iteration 3/400"
    bpy.context.scene.foil.last_summary = "'Box_foil': 642 vertices"
    drawn = set()
    fake_run = type("Run", (), {})()
    if running:
        job.RUNNING.add(fake_run)
    try:
        for cls in panel.classes:
            log = []
            assert cls.poll(bpy.context)
            cls.draw(type("Self", (), {"layout": Layout(log)})(), bpy.context)
            drawn |= {name for kind, name in log if kind == "prop"}
            if cls is panel.FOIL_PT_main:
                assert ("operator", "foil.wrap") in log
                assert any(k == "progress" for k, _ in log) == running
                assert ("label", "Will wrap: Box") in log
    finally:
        status.running = False
        job.RUNNING.discard(fake_run)
    settings = bpy.context.scene.foil
    from foil_addon import paramspec
    for spec in paramspec.SPECS:
        assert spec.name in drawn and (not spec.nullable or spec.auto_name in drawn)
    for name in ("source", "frames_per_iteration", "playback_stride", "replace_previous", "on_cancel",
                 "detail_size", "detail_size_auto", "animation_timing", "animation_length",
                 "fit_frame_range", "result"):
        assert name in drawn and name in settings.bl_rna.properties


@pytest.mark.parametrize("target, frames, expect", [
    (3000, 400, None),                      # fits as asked
    (300_000, 400, "fewer frames"),         # fits by recording fewer frames
    (4_000_000, 2, "over the limit"),       # does not fit at all
])
def test_the_estimate_says_how_the_next_wrap_fits_memory(empty_file, target, frames, expect):
    from foil_addon import props
    obj = mesh_object("Box", paper_box())
    settings = bpy.context.scene.foil
    settings.source = obj
    props.settings_from_values(settings, {"target_vertices": target, "max_frames": frames})
    text = panel._estimate(bpy.context, settings)
    assert text.startswith("Estimate: 12 points")
    if expect is None:
        assert " - " not in text
    else:
        assert expect in text


def _draw_main(context) -> list:
    log = []
    panel.FOIL_PT_main.draw(type("Self", (), {"layout": Layout(log)})(), context)
    return log


def test_the_panel_says_why_a_camera_cannot_be_wrapped(empty_file):
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.view_layer.objects.active = cam
    labels = [text for kind, text in _draw_main(bpy.context) if kind == "label"]
    assert not any(t.startswith("Will wrap") for t in labels)
    assert any("'Cam' is a camera object" in t for t in labels)


def test_the_estimate_counts_the_evaluated_points(empty_file):
    obj = mesh_object("Box", paper_box())
    obj.modifiers.new("Array", "ARRAY").count = 3
    text = panel._estimate(bpy.context, bpy.context.scene.foil)
    assert text.startswith("Estimate: 36 points")


def test_menu_entries_name_operators_that_exist(empty_file):
    from foil_addon import menus
    for _menu, draw in menus.MENUS:
        log = []
        draw(type("Self", (), {"layout": Layout(log)})(), bpy.context)
        assert ("operator", "foil.wrap") in log


@pytest.mark.parametrize("result, expect", [("ANIMATION", "Shape keys: "), ("BOTH", "Shape keys: "),
                                            ("FINAL", "no shape keys")])
def test_the_estimate_says_what_the_shape_keys_add_to_the_file(empty_file, result, expect):
    mesh_object("Box", paper_box())
    bpy.context.scene.foil.result = result
    text = panel._estimate(bpy.context, bpy.context.scene.foil)
    assert expect in text and ("MiB in the .blend" in text) == (result != "FINAL")
