"""Blender properties: one ``FoilSettings`` group on the Scene, generated from ``FoilParams``.

Every FoilParams field becomes a property of the same name (so names never drift from the core);
a field that may be None gets a ``<name>_auto`` toggle beside it ("Auto": derive from the cloud).
The add-on's own settings (source, playback, output) follow. ``FoilStatus`` on the WindowManager
holds what the panel shows of a running wrap; it is display only, the run itself lives on the
operator.
"""

from __future__ import annotations

import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from . import detail, paramspec
from .core.params import FoilParams

SOURCE_TYPES = {"MESH", "POINTCLOUD"}


def _source_poll(_self, obj) -> bool:
    return obj.type in SOURCE_TYPES and "foil_source" not in obj


def _value_property(spec: paramspec.ParamSpec, default):
    common = dict(name=spec.label, description=spec.tooltip)
    limits = {key: value for key, value in (("min", spec.hard_min), ("max", spec.hard_max),
                                            ("soft_min", spec.soft_min), ("soft_max", spec.soft_max))
              if value is not None}
    if spec.kind is bool:
        return BoolProperty(default=bool(default), **common)
    if spec.kind is str:
        if spec.choices:
            items = [(c, c.replace("-", " ").title(), spec.tooltip) for c in spec.choices]
            return EnumProperty(items=items, default=str(default), **common)
        return StringProperty(default=str(default), **common)
    if spec.kind is int:
        return IntProperty(default=int(default), **common, **{k: int(v) for k, v in limits.items()})
    subtype = "DISTANCE" if spec.is_length else "NONE"
    return FloatProperty(default=float(default), subtype=subtype, precision=spec.precision, step=1,
                         **common, **{k: float(v) for k, v in limits.items()})


def _param_annotations() -> dict:
    annotations = {}
    for spec in paramspec.SPECS:
        if spec.nullable:
            annotations[spec.auto_name] = BoolProperty(
                name="Auto", default=spec.default is None,
                description="Derive the value from the cloud")
            annotations[spec.name] = _value_property(
                spec, spec.default if spec.default is not None else spec.manual)
        else:
            annotations[spec.name] = _value_property(spec, spec.default)
    return annotations


_SETTINGS_ANNOTATIONS = {
    "source": PointerProperty(
        name="Source", type=bpy.types.Object, poll=_source_poll,
        description="Mesh or point cloud to wrap (its evaluated geometry, in world space). "
                    "Empty: the active object"),
    "detail_size": FloatProperty(
        name="Detail Size", default=0.05, min=1e-6, soft_min=1e-4, soft_max=10.0, precision=4,
        subtype="DISTANCE", step=1,
        description="About how long the foil's edges are, in scene units (sets Target Vertices "
                    "from the source's size)"),
    "detail_size_auto": BoolProperty(
        name="Auto", default=True,
        description="Derive the detail from the cloud's point spacing"),
    "animation_timing": EnumProperty(
        name="Timing", default="SCENE",
        items=[("SCENE", "Scene Range", "The contraction fills the scene's frame range, which "
                "stays as it is"),
               ("LENGTH", "Length", "The contraction lasts Animation Length frames from the "
                "scene's start frame"),
               ("ITERATIONS", "Per Iteration", "Frames per Iteration scene frames for each "
                "simulation iteration")],
        description="How long the contraction plays"),
    "animation_length": IntProperty(
        name="Animation Length", default=250, min=1, soft_max=2000,
        description="Frames the contraction lasts, from the scene's start frame"),
    "frames_per_iteration": FloatProperty(
        name="Frames per Iteration", default=0.25, min=1e-4, soft_max=10.0, precision=3,
        description="Scene frames of playback per simulation iteration"),
    "playback_stride": IntProperty(
        name="Key Stride", default=1, min=1, soft_max=50,
        description="Make a shape key of every n-th recorded frame (the first and last are "
                    "always kept)"),
    "fit_frame_range": BoolProperty(
        name="Set Frame Range", default=False,
        description="Set the scene's frame range to the contraction and go to its last frame"),
    "result": EnumProperty(
        name="Result", default="ANIMATION",
        items=[("ANIMATION", "Animation", "Shape keys play the contraction; exporters and "
                "modifiers get the shape at the current frame"),
               ("FINAL", "Final Mesh Only", "The final foil alone, no shape keys: exporters get "
                "it at every frame and the file stays small"),
               ("BOTH", "Final Mesh + Animated Copy", "The foil is final; the animation is kept "
                "on a copy in the Foil Animations collection, which exporters do not see")],
        description="What the wrap adds: the animation, the final mesh, or both"),
    "carry_attributes": BoolProperty(
        name="Carry Colours", default=True,
        description="Give each foil vertex the colour and other point attributes of its nearest "
                    "cloud point"),
    "combine_selected": BoolProperty(
        name="Selected as One Cloud", default=False,
        description="Wrap the other selected mesh and point cloud objects with the source, as "
                    "one cloud (the foil takes the source's transform)"),
    "replace_previous": BoolProperty(
        name="Replace Previous Foil", default=False,
        description="Delete the foil made earlier from the same source before adding the new one"),
    "on_cancel": EnumProperty(
        name="On Cancel", default="KEEP",
        items=[("KEEP", "Keep Frames So Far", "Esc keeps a foil of the frames recorded so far"),
               ("DISCARD", "Discard", "Esc leaves the scene as it was before the wrap")],
        description="What Esc or the panel's Cancel does to a running wrap"),
    "last_summary": StringProperty(name="Last Run", default="",
                                   description="What the last wrap in this scene did"),
}

FoilSettings = type("FoilSettings", (bpy.types.PropertyGroup,), {
    "__doc__": "Foil wrap settings (parameters of the core's FoilParams plus playback).",
    "__annotations__": {**_param_annotations(), **_SETTINGS_ANNOTATIONS},
})


class FoilStatus(bpy.types.PropertyGroup):
    """What the panel shows while a wrap runs (not saved with the file)."""

    running: BoolProperty(name="Running", default=False, options={"SKIP_SAVE"})
    progress: FloatProperty(name="Progress", default=0.0, min=0.0, max=1.0, subtype="FACTOR",
                            options={"SKIP_SAVE"})
    text: StringProperty(name="Status", default="", options={"SKIP_SAVE"})


def params_from_settings(settings, sources=(), depsgraph=None) -> FoilParams:
    """FoilParams from a ``FoilSettings``; ValueError (from the core) names a bad value. A Detail
    Size set by hand replaces Target Vertices (and Subdivisions), sized on ``sources`` (an
    object or a list: what will be wrapped)."""
    values = {}
    for spec in paramspec.SPECS:
        if spec.nullable and getattr(settings, spec.auto_name):
            values[spec.name] = None
        else:
            values[spec.name] = getattr(settings, spec.name)
    sources = [sources] if isinstance(sources, bpy.types.ID) else [s for s in sources if s]
    if not settings.detail_size_auto and sources:
        depsgraph = depsgraph if depsgraph is not None else bpy.context.evaluated_depsgraph_get()
        area = detail.surface_area_guess(detail.world_box_size(sources, depsgraph))
        values.update(subdivisions=None,
                      target_vertices=detail.target_vertices(area, settings.detail_size))
    return paramspec.params_from_values(values)


def settings_from_values(settings, values: dict) -> None:
    """Write {field: value} into ``settings``; None switches the field's "Auto" on."""
    for name, value in values.items():
        spec = paramspec.BY_NAME[name]
        if spec.nullable:
            setattr(settings, spec.auto_name, value is None)
            if value is None:
                continue
        setattr(settings, name, value)


classes = (FoilSettings, FoilStatus)


def register_properties() -> None:
    bpy.types.Scene.foil = PointerProperty(type=FoilSettings, name="Foil")
    bpy.types.WindowManager.foil_status = PointerProperty(type=FoilStatus, name="Foil Status")


def unregister_properties() -> None:
    del bpy.types.WindowManager.foil_status
    del bpy.types.Scene.foil
