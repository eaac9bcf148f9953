"""Menu entries, so F3 search and the menus find Foil: Object menu and the object right-click
menu ("Wrap in Foil", "Apply Final Shape"), and Add > Mesh ("Foil Around Selection": the wrap adds
a mesh object). Removed again on unregister
(tests/blender/test_bl_register.py)."""

from __future__ import annotations

import bpy


def _draw_object_menu(self, _context) -> None:
    layout = self.layout
    layout.separator()
    layout.operator("foil.wrap", text="Wrap in Foil", icon="MOD_SHRINKWRAP")
    layout.operator("foil.apply_final_shape", text="Apply Final Foil Shape")


def _draw_context_menu(self, _context) -> None:
    self.layout.separator()
    self.layout.operator("foil.wrap", text="Wrap in Foil", icon="MOD_SHRINKWRAP")


def _draw_add_menu(self, _context) -> None:
    self.layout.separator()
    self.layout.operator("foil.wrap", text="Foil Around Selection", icon="MOD_SHRINKWRAP")


MENUS = (("VIEW3D_MT_object", _draw_object_menu),
         ("VIEW3D_MT_object_context_menu", _draw_context_menu),
         ("VIEW3D_MT_mesh_add", _draw_add_menu))


def register() -> None:
    for menu, draw in MENUS:
        getattr(bpy.types, menu).append(draw)


def unregister() -> None:
    for menu, draw in MENUS:
        getattr(bpy.types, menu).remove(draw)


def installed() -> bool:
    """Every entry is in its menu (what the registration test checks)."""
    return all(draw in getattr(bpy.types, menu)._dyn_ui_initialize() for menu, draw in MENUS)
