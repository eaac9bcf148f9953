"""Add-on preferences reach the core: the memory ceiling the estimate (and the wrap) must fit,
and the threads a wrap's large batches use."""

from types import SimpleNamespace

import bpy

from blhelpers import mesh_object, paper_box
from foil_addon import panel, prefs, props
from foil_addon.core import budget
from foil_addon.core.geometry import parallel


def test_preferences_are_registered_with_the_addon(addon):
    assert issubclass(prefs.FoilPreferences, bpy.types.AddonPreferences)
    assert prefs.FoilPreferences.bl_idname == "foil_addon"
    assert budget.DEFAULT_CEILING == 2 * budget.GIB and parallel.QUERY_WORKERS == -1


def test_a_lower_ceiling_and_one_thread_reach_the_core(empty_file, monkeypatch):
    chosen = SimpleNamespace(memory_ceiling_gib=0.25, threads=1)
    monkeypatch.setattr(prefs, "preferences", lambda context=None: chosen)
    mesh_object("Box", paper_box())
    settings = bpy.context.scene.foil
    props.settings_from_values(settings, {"target_vertices": 10_000})
    try:
        prefs.apply()
        assert budget.DEFAULT_CEILING == budget.GIB // 4 and parallel.QUERY_WORKERS == 1
        assert " - fewer frames" in panel._estimate(bpy.context, settings)  # fits 2 GiB, not 0.25
    finally:
        prefs.restore()
    assert budget.DEFAULT_CEILING == 2 * budget.GIB and parallel.QUERY_WORKERS == -1
    monkeypatch.undo()
    assert " - " not in panel._estimate(bpy.context, settings).split(". Shape keys")[0]
