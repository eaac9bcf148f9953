"""What every Blender fault test checks afterwards: a consistent scene, nothing left running."""

from __future__ import annotations

import bpy
import numpy as np

from blhelpers import edge_face_counts
from foil_addon import handlers, job, meshio


def snapshot(obj) -> tuple:
    """What 'the source untouched' compares: name, vertex coordinates, transform, modifiers."""
    return (obj.name, meshio.read_positions(obj.data).tobytes(),
            tuple(obj.location), tuple(obj.rotation_euler), tuple(obj.scale), len(obj.modifiers),
            obj.data.shape_keys is None)


def assert_consistent(foils_expected: dict | None = None) -> None:
    """No wrap running, no preview, no timer, no orphan data; every foil closed with keys that
    match its F-curve. ``foils_expected``: {foil name: source name}."""
    assert not job.RUNNING, "a wrap is still registered as running"
    assert not bpy.context.window_manager.foil_status.running
    for name, handler in handlers.HANDLERS:
        assert list(getattr(bpy.app.handlers, name)).count(handler) == 1, name
    assert not [o.name for o in bpy.data.objects if job.PREVIEW_PROP in o], "a preview is left"
    assert not [m.name for m in bpy.data.meshes if m.users == 0], "orphan meshes"
    assert not [a.name for a in bpy.data.actions if a.users == 0], "orphan actions"
    foils = {o.name: getattr(o.get("foil_source"), "name", None)  # an ID pointer to the source
             for o in bpy.data.objects if "foil_iterations" in o}
    assert foils == (foils_expected or {}), foils
    for name in foils:
        obj = bpy.data.objects[name]
        assert (edge_face_counts(obj.data) == 2).all(), f"{name} is not closed"
        keys = obj.data.shape_keys
        fcurve = meshio._fcurves_of(keys.animation_data).find("eval_time")
        assert len(fcurve.keyframe_points) == len(keys.key_blocks) - 1 >= 2
        for block in keys.key_blocks:
            co = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
            block.points.foreach_get("co", co)
            assert np.isfinite(co).all()


def reload(path) -> None:
    """Open ``path`` again, as a user checking the saved file would."""
    bpy.ops.wm.open_mainfile(filepath=str(path))
