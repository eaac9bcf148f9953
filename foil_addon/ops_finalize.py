"""``foil.apply_final_shape``: give exporters the final foil (see ``finalize``)."""

from __future__ import annotations

import bpy
from bpy.props import BoolProperty

from . import finalize


def _targets(context) -> list:
    selected = getattr(context, "selected_objects", None) or []
    active = getattr(context, "active_object", None)
    objects = list(selected) + ([active] if active is not None and active not in selected else [])
    return [o for o in objects if finalize.is_animated_foil(o)]


class FOIL_OT_apply_final_shape(bpy.types.Operator):
    """Remove the contraction's shape keys so exporters and modifiers get the final foil at every frame"""

    bl_idname = "foil.apply_final_shape"
    bl_label = "Apply Final Shape"
    bl_options = {"REGISTER", "UNDO"}

    keep_animation: BoolProperty(
        name="Keep Animation on a Copy", default=False,
        description="Keep the contraction on a copy in the Foil Animations collection, which "
                    "is excluded from the view layer so exporters do not see it")

    @classmethod
    def poll(cls, context):
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode first")
            return False
        if not _targets(context):
            cls.poll_message_set("Select a foil that still has its contraction animation")
            return False
        return True

    def execute(self, context):
        foils = _targets(context)
        for obj in foils:
            finalize.apply_final_shape(obj, context.scene, keep_animation=self.keep_animation)
        kept = " (animation kept on a copy)" if self.keep_animation else ""
        self.report({"INFO"}, f"Foil: final shape applied to {len(foils)} object(s){kept}")
        return {"FINISHED"}


classes = (FOIL_OT_apply_final_shape,)
