"""The final surface for exporters: a foil's shape keys follow the playhead, so an OBJ/STL/glTF
export, a Boolean or the 3D-Print Toolbox at any frame but the last sees a half-contracted foil.

``apply_final_shape`` removes the shape keys and their action (the mesh itself already holds the
final foil), optionally keeping the animation on a copy in a "Foil Animations" collection that
is excluded from the view layers, so exporters and modifiers never see it
(tests/blender/test_bl_finalize.py).
"""

from __future__ import annotations

import bpy

from . import meshio

ANIMATIONS_COLLECTION = "Foil Animations"


def is_animated_foil(obj) -> bool:
    from .api import is_foil  # api imports this module
    return is_foil(obj) and obj.type == "MESH" and obj.data.shape_keys is not None


def _animations_collection(scene):
    """The scene's collection for animated copies, excluded from every view layer."""
    collection = bpy.data.collections.get(ANIMATIONS_COLLECTION)
    if collection is None:
        collection = bpy.data.collections.new(ANIMATIONS_COLLECTION)
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    for view_layer in scene.view_layers:
        layer = view_layer.layer_collection.children.get(collection.name)
        if layer is not None:
            layer.exclude = True
    return collection


def _animated_copy(obj, scene):
    copy = obj.copy()
    copy.data = obj.data.copy()   # the mesh's shape keys (and their action) come along
    copy.name = f"{obj.name} Animation"
    _animations_collection(scene).objects.link(copy)
    return copy


def apply_final_shape(obj, scene, keep_animation: bool = False):
    """Make ``obj`` (a foil) its final shape for good; returns the animated copy or None."""
    copy = _animated_copy(obj, scene) if keep_animation else None
    key = obj.data.shape_keys
    action = key.animation_data.action if key.animation_data else None
    obj.shape_key_clear()
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)
    return copy


def export_note(obj, scene) -> str | None:
    """What exporters get from ``obj`` now, for the panel; None when it is not an animated foil."""
    if not is_animated_foil(obj):
        return None
    key = obj.data.shape_keys
    anim = key.animation_data
    fcurve = meshio._fcurves_of(anim).find("eval_time") if anim and anim.action else None
    last = int(round(fcurve.keyframe_points[-1].co[0])) if fcurve is not None else scene.frame_end
    if scene.frame_current >= last:
        return f"Exporters get the final shape (frame {scene.frame_current} >= {last})."
    return (f"Exporters get the shape at frame {scene.frame_current}; the final one is at frame "
            f"{last}. Apply Final Shape before exporting.")
