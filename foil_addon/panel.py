"""The "Foil" tab of the 3D Viewport sidebar: source, Wrap button, estimate and progress, the
artist's controls (Detail Size, animation length), output and what exporters get; the paper's
parameters in an Advanced sub-panel, one child per group (generated from ``paramspec.groups()``).
"""

from __future__ import annotations

import re

import bpy

from . import finalize, job, ops_presets, paramspec, prefs, props, source
from .core import budget
from .ops_wrap import FOIL_OT_wrap, extra_sources, resolve_source, why_not_wrappable


class _FoilPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Foil"

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "foil")


class FOIL_PT_main(_FoilPanel, bpy.types.Panel):
    bl_label = "Foil"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.foil
        status = context.window_manager.foil_status
        running = status.running and bool(job.RUNNING)  # a status saved mid-run is not a run
        problem = _draw_source(layout.column(), context, settings)
        ops_presets.draw_preset_row(layout)
        row = layout.row()
        row.scale_y = 1.5
        row.enabled = not running and problem is None
        row.operator(FOIL_OT_wrap.bl_idname, icon="MOD_SHRINKWRAP")
        if not running and problem is None and (estimate := _estimate(context, settings)):
            for line in _wrap(estimate, 40):
                layout.label(text=line)
        _draw_status(layout, settings, status, running)
        _draw_artist_controls(layout.column(), settings)
        col = layout.column(heading="Output")
        col.prop(settings, "result")
        col.prop(settings, "carry_attributes")
        col.prop(settings, "replace_previous")
        col.prop(settings, "on_cancel")
        _draw_export(layout, context)


def _draw_source(col, context, settings) -> str | None:
    """Source, and what will be wrapped or why nothing can be; returns the problem or None."""
    col.prop(settings, "source")
    problem = why_not_wrappable(context)
    if problem is not None:
        first, *rest = _wrap(problem, 40)
        col.label(text=first, icon="ERROR")
        for line in rest:
            col.label(text=line)
    else:
        primary = resolve_source(context)
        others = extra_sources(context, primary)
        if settings.source is None or others:
            more = f" + {len(others)} selected" if others else ""
            col.label(text=f"Will wrap: {primary.name}{more}", icon="OBJECT_DATA")
    col.prop(settings, "combine_selected")
    return problem


def _draw_status(layout, settings, status, running: bool) -> None:
    if running:
        box = layout.box()
        if hasattr(box, "progress"):
            box.progress(factor=status.progress, type="BAR", text=f"{status.progress:.0%}")
        for line in _wrap(status.text.removeprefix("Foil: "), 40):
            box.label(text=line)
        box.operator("foil.cancel_wrap", icon="CANCEL")
    elif settings.last_summary:
        box = layout.box()
        box.label(text="Last Run", icon="INFO")
        for line in _wrap(settings.last_summary, 40):
            box.label(text=line)


def _draw_artist_controls(col, settings) -> None:
    """What an artist sets: how fine the foil is and how long the contraction plays."""
    col.use_property_split = True
    col.use_property_decorate = False
    row = col.row(align=True)
    row.prop(settings, "detail_size_auto", text="", icon="AUTO")
    sub = row.row(align=True)
    sub.active = not settings.detail_size_auto
    sub.prop(settings, "detail_size")
    col.prop(settings, "animation_timing")
    sub = col.column()
    sub.active = settings.animation_timing == "LENGTH"
    sub.prop(settings, "animation_length")
    col.prop(settings, "fit_frame_range")


def _draw_export(layout, context) -> None:
    """What exporters get from the active foil, and the button that gives them the final shape."""
    obj = getattr(context, "active_object", None)
    note = finalize.export_note(obj, context.scene)
    if note is None:
        return
    box = layout.box()
    first, *rest = _wrap(note, 40)
    box.label(text=first, icon="EXPORT")
    for line in rest:
        box.label(text=line)
    box.operator("foil.apply_final_shape", icon="CHECKMARK")


def _estimate(context, settings) -> str | None:
    """What the next wrap will record and need, from the points the depsgraph evaluates (counted,
    not read: cheap to draw); None when there is nothing to estimate."""
    try:
        obj = settings.source or resolve_source(context)
        depsgraph = context.evaluated_depsgraph_get()
        sources = [obj, *extra_sources(context, obj)]
        count = sum(source.point_count(o, depsgraph) for o in sources)
        params = props.params_from_settings(settings, sources, depsgraph)
    except (ValueError, AttributeError, ReferenceError):
        return None
    if count < 4:
        return None
    try:
        est = budget.check_memory(count, params, shape_keys=True, ceiling=prefs.ceiling())
        warning = (f" - fewer frames ({est.max_frames}) to fit memory"
                   if est.max_frames < params.max_frames else "")
    except ValueError:       # refused: show what it would have needed
        est = budget.estimate(count, params, shape_keys=True)
        warning = " - over the limit: decimate, or lower target vertices or max frames"
    return f"Estimate: {est.describe()}{warning}. {_shape_key_size(settings, est)}"


def _shape_key_size(settings, est) -> str:
    """What the shape keys will add to the .blend file (Final Mesh Only adds none)."""
    if settings.result == "FINAL":
        return "Final mesh only: no shape keys in the .blend."
    keys = 1 + -(-est.frames // max(1, settings.playback_stride))
    size = keys * est.vertices * budget.SHAPE_KEY_BYTES_PER_VERTEX
    return f"Shape keys: {keys} keys, about {size / (1 << 20):.1f} MiB in the .blend."


def _wrap(text: str, width: int) -> list[str]:
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return lines + ([line] if line else [])


def _draw_spec(layout, settings, spec: paramspec.ParamSpec) -> None:
    if spec.nullable:
        row = layout.row(align=True)
        row.prop(settings, spec.auto_name, text="", icon="AUTO")
        sub = row.row(align=True)
        sub.active = not getattr(settings, spec.auto_name)
        sub.prop(settings, spec.name, text=f"{spec.label} (Auto)" if not sub.active else spec.label)
    else:
        layout.prop(settings, spec.name)


class FOIL_PT_advanced(_FoilPanel, bpy.types.Panel):
    """The paper's parameters, one sub-panel per group (the artist's controls are above)."""

    bl_label = "Advanced"
    bl_parent_id = "FOIL_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        self.layout.label(text="The paper's parameters, by section")


def _group_panel(title: str, reference: str, specs: list[paramspec.ParamSpec], extra=()):
    slug = re.sub(r"\W+", "_", title.lower()).strip("_")

    def draw(self, context):
        settings = context.scene.foil
        col = self.layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        for spec in specs:
            _draw_spec(col, settings, spec)
        for name in extra:
            col.prop(settings, name)
        if reference:
            col.label(text=f"Paper: {reference}")

    return type(f"FOIL_PT_{slug}", (_FoilPanel, bpy.types.Panel), {
        "bl_label": title, "bl_parent_id": "FOIL_PT_advanced", "bl_options": {"DEFAULT_CLOSED"},
        "draw": draw, "__doc__": f"Foil parameters: {title}"})


PLAYBACK = ("frames_per_iteration", "playback_stride")


def _group_panels():
    panels = [_group_panel(title, ref, specs, PLAYBACK if title == "Recording" else ())
              for title, ref, specs in paramspec.groups()]
    if not any(p.bl_label == "Recording" for p in panels):
        panels.append(_group_panel("Playback", "", [], PLAYBACK))
    return tuple(panels)


classes = (FOIL_PT_main, FOIL_PT_advanced, *_group_panels())
