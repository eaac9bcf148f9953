"""Registering and unregistering the add-on, twice, leaves Blender as it was."""

import bpy

import foil_addon
from foil_addon import cli, handlers, menus


def _state():
    return dict(
        scene_prop=hasattr(bpy.types.Scene, "foil"),
        wm_prop=hasattr(bpy.types.WindowManager, "foil_status"),
        operator=hasattr(bpy.types, "FOIL_OT_wrap"),
        panel=hasattr(bpy.types, "FOIL_PT_main"),
        **{f"handler_{name}": handler in getattr(bpy.app.handlers, name)
           for name, handler in handlers.HANDLERS},
        cli=cli._handle is not None,
        menus=menus.installed(),
        menu_entry_any=any(draw in getattr(bpy.types, menu)._dyn_ui_initialize()
                           for menu, draw in menus.MENUS),
    )


def test_register_unregister_twice(addon):
    # the session fixture has registered it once already: take it down and cycle twice
    foil_addon.unregister()
    try:
        assert not any(_state().values()), _state()
        for _ in range(2):
            foil_addon.register()
            assert all(_state().values()), _state()
            assert "wrap" in dir(bpy.ops.foil)
            foil_addon.unregister()
            assert not any(_state().values()), _state()
    finally:
        foil_addon.register()  # leave it as the session fixture expects


def test_every_class_follows_blender_naming(addon):
    for cls in foil_addon.classes():
        name = cls.__name__
        if issubclass(cls, bpy.types.Operator):
            assert name.startswith("FOIL_OT_") and cls.bl_idname.startswith("foil.")
        elif issubclass(cls, bpy.types.Panel):
            assert name.startswith("FOIL_PT_") and cls.bl_category == "Foil"


def test_sidebar_has_a_subpanel_per_paper_group(addon):
    from foil_addon import panel, paramspec
    labels = {cls.bl_label for cls in panel.classes}
    for title, _ref, _specs in paramspec.groups():
        assert title in labels
    for expected in ("Foil", "Physics", "Constraints", "Smoothing and Refinement", "Convergence",
                     "Recording"):
        assert expected in labels
