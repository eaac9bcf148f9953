"""Add-on preferences: the memory ceiling a wrap must fit and the threads its large batches use.

They set the core's module settings (``budget.DEFAULT_CEILING``, ``parallel.QUERY_WORKERS``) when
the add-on is registered and whenever they change, and restore them on unregister; the panel's
estimate reads the ceiling from here (tests/blender/test_bl_prefs.py).
"""

from __future__ import annotations

import bpy
from bpy.props import FloatProperty, IntProperty

from .core import budget
from .core.geometry import parallel

#: the add-on's module name: the extension's package (bl_ext.<repo>.foil) or foil_addon itself
ADDON_ID = __package__.removesuffix(".foil_addon")
_CORE_DEFAULTS = {"ceiling": budget.DEFAULT_CEILING, "workers": parallel.QUERY_WORKERS}


def _changed(self, _context) -> None:
    apply(self)


class FoilPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    memory_ceiling_gib: FloatProperty(
        name="Memory Ceiling", default=budget.DEFAULT_CEILING / budget.GIB, min=0.25,
        soft_max=64.0, precision=2, update=_changed,
        description="A wrap that would need more memory than this many GiB records fewer frames "
                    "or is refused before it starts")
    threads: IntProperty(
        name="Threads", default=0, min=0, soft_max=64, update=_changed,
        description="Threads for the simulation's large batches (point queries and tests, "
                    "exact face tests, history tests); 0 uses every core")

    def draw(self, _context):
        col = self.layout.column()
        col.use_property_split = True
        col.prop(self, "memory_ceiling_gib")
        col.prop(self, "threads")


def preferences(context=None):
    """This add-on's preferences, or None when it runs unregistered as an add-on (tests)."""
    addon = (context or bpy.context).preferences.addons.get(ADDON_ID)
    return addon.preferences if addon is not None else None


def ceiling(prefs=None) -> int:
    """The memory ceiling in bytes."""
    prefs = prefs if prefs is not None else preferences()
    if prefs is None:
        return _CORE_DEFAULTS["ceiling"]
    return int(prefs.memory_ceiling_gib * budget.GIB)


def apply(prefs=None) -> None:
    """Hand the preferences to the core."""
    prefs = prefs if prefs is not None else preferences()
    budget.DEFAULT_CEILING = ceiling(prefs)
    threads = prefs.threads if prefs is not None else 0
    parallel.QUERY_WORKERS = threads if threads > 0 else -1


def restore() -> None:
    budget.DEFAULT_CEILING = _CORE_DEFAULTS["ceiling"]
    parallel.QUERY_WORKERS = _CORE_DEFAULTS["workers"]


classes = (FoilPreferences,)
