"""Presets: the shipped ones (``presets.json``, data, applied by ``foil.apply_preset``) and the
user's own, with Blender's preset system: ``foil.add_preset`` (AddPresetBase, + and - beside the
menu) writes them into the extension's user folder (``bpy.utils.extension_path_user``), never
the add-on's, and ``FOIL_MT_presets`` lists both (tests/blender/test_bl_presets.py).
"""

from __future__ import annotations

import os

import bpy
from bl_operators.presets import AddPresetBase
from bpy.props import EnumProperty

from . import paramspec, prefs, presets, props

PRESET_SUBDIR = "foil"

#: what a user preset stores: every parameter (and its Auto) and the artist's controls
PRESET_FIELDS = (*[n for s in paramspec.SPECS for n in ((s.auto_name, s.name) if s.nullable else (s.name,))],
                 "detail_size_auto", "detail_size", "animation_timing", "animation_length",
                 "frames_per_iteration", "playback_stride", "fit_frame_range", "result")


def user_root(create: bool = False) -> str | None:
    """The extension's user folder (its presets/foil holds the user presets); None when the
    add-on runs from a source tree rather than as an installed extension."""
    if not prefs.ADDON_ID.startswith("bl_ext."):
        return None
    return bpy.utils.extension_path_user(prefs.ADDON_ID, create=create)


def _preset_items(_self, _context):
    return [(name, name, preset.get("description", name))
            for name, preset in presets.PRESETS.items()]


class FOIL_OT_apply_preset(bpy.types.Operator):
    """Set every Foil parameter from a shipped preset (the core's defaults for anything it leaves out)"""

    bl_idname = "foil.apply_preset"
    bl_label = "Apply Foil Preset"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", items=_preset_items)

    def execute(self, context):
        props.settings_from_values(context.scene.foil, presets.preset_values(self.preset))
        self.report({"INFO"}, f"Foil: preset '{self.preset}' applied")
        return {"FINISHED"}


class FOIL_MT_presets(bpy.types.Menu):
    """The shipped presets, then the user's own"""

    bl_label = "Foil Presets"
    preset_subdir = PRESET_SUBDIR
    preset_operator = "script.execute_preset"

    def draw(self, context):
        layout = self.layout
        for name, preset in presets.PRESETS.items():
            layout.operator("foil.apply_preset", text=name).preset = name
        layout.separator()
        bpy.types.Menu.draw_preset(self, context)


class FOIL_OT_add_preset(AddPresetBase, bpy.types.Operator):
    """Save the Foil settings as a preset of your own, or remove one"""

    bl_idname = "foil.add_preset"
    bl_label = "Add Foil Preset"
    preset_menu = "FOIL_MT_presets"
    preset_subdir = PRESET_SUBDIR
    preset_defines = ["foil = bpy.context.scene.foil"]
    preset_values = [f"foil.{name}" for name in PRESET_FIELDS]

    def add(self, context, filepath):
        """Write the preset into the extension's user folder (Blender's default would be the
        user scripts folder it passes as ``filepath``)."""
        root = user_root(create=True)
        if root is not None:
            folder = os.path.join(root, "presets", PRESET_SUBDIR)
            os.makedirs(folder, exist_ok=True)
            filepath = os.path.join(folder, os.path.basename(filepath))
        settings = context.scene.foil
        lines = ["import bpy", *self.preset_defines, ""]
        lines += [f"foil.{name} = {getattr(settings, name)!r}" for name in PRESET_FIELDS]
        with open(filepath, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")


def draw_preset_row(layout) -> None:
    """The preset menu with + and - beside it."""
    row = layout.row(align=True)
    row.menu("FOIL_MT_presets", text=FOIL_MT_presets.bl_label, icon="PRESET")
    row.operator("foil.add_preset", text="", icon="ADD")
    row.operator("foil.add_preset", text="", icon="REMOVE").remove_active = True


_registered_path: list[str] = []


def register_preset_path() -> None:
    """Let Blender's preset lookup search the extension's user folder."""
    root = user_root(create=True)
    if root is not None and root not in _registered_path:
        bpy.utils.register_preset_path(root)
        _registered_path.append(root)


def unregister_preset_path() -> None:
    while _registered_path:
        bpy.utils.unregister_preset_path(_registered_path.pop())


classes = (FOIL_OT_apply_preset, FOIL_MT_presets, FOIL_OT_add_preset)
