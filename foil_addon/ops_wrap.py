"""``foil.wrap``: wrap the source in a foil, interactively (modal, with a live preview) or to the end.

``invoke`` (a click in the UI) steps the simulation in a worker thread (``job.Stepper``); a window
manager timer shows the newest state as the foil contracts and, at the end, writes the foil object
a few shape keys per tick, so no tick keeps the main thread much longer than ``TICK_BUDGET``.
Only Esc or the panel's Cancel (``foil.cancel_wrap``) stops it, keeping the frames so far or
nothing, as the panel says; every other event passes through. ``execute`` (scripts,
``blender -b``, where timers never fire) runs the same ``Stepper`` to the end in its own thread.
Either way exactly one foil object is added, in one undo step; errors are reported, never raised
as tracebacks.

No ``REGISTER`` (so no Adjust Last Operation panel and no Repeat Last): a redo would run
``execute``, a whole wrap with no progress and no Esc, to change what the panel sets anyway.
"""

from __future__ import annotations

import traceback

import bpy
from bpy.props import StringProperty

from . import api, props
from .job import PREVIEW_PROP, RUNNING, WrapJob
from .source import SourceError, source_problem

TICK_BUDGET = 0.030     # seconds of writing the foil object per timer tick, at the end
TIMER_INTERVAL = 0.05   # seconds between ticks: the preview and progress follow at 20 Hz


def resolve_source(context, name: str = ""):
    """The object to wrap: ``name``, else the panel's Source, else the active object (a foil made
    by Foil stands for its source, so a second click re-wraps the same cloud)."""
    if name:
        obj = bpy.data.objects.get(name)
        if obj is None:
            raise SourceError(f"There is no object named '{name}' to wrap.")
        return obj
    settings = context.scene.foil
    if settings.source is not None:
        return settings.source
    view_layer = getattr(context, "view_layer", None)
    obj = view_layer.objects.active if view_layer is not None else None
    return api.source_of(obj) or obj


def extra_sources(context, primary) -> list:
    """The other selected point objects wrapped with ``primary`` when Selected as One Cloud is
    on (foils and the preview are never part of a cloud)."""
    if primary is None or not context.scene.foil.combine_selected:
        return []
    selected = getattr(context, "selected_objects", None) or []
    return [o for o in selected if o != primary and source_problem(o) is None
            and not api.is_foil(o) and PREVIEW_PROP not in o]


def interactive() -> bool:
    """Blender with a UI (poll is strict there; scripts run headless pass ``source``)."""
    return not bpy.app.background


def why_not_wrappable(context) -> str | None:
    """Why the Wrap button is off (no scene settings, no source, not a point object), or None."""
    if context.scene is None or not hasattr(context.scene, "foil"):
        return "Foil is not set up in this scene"
    try:
        return source_problem(resolve_source(context))
    except SourceError as exc:
        return str(exc)


def playback_from_settings(settings, scene=None) -> dict:
    """``api.create_foil_object``'s playback keywords from the panel (the scene's frame range is
    kept unless Set Frame Range is on)."""
    scene = scene if scene is not None else settings.id_data
    frames = {"SCENE": max(1, scene.frame_end - scene.frame_start),
              "LENGTH": settings.animation_length, "ITERATIONS": None}[settings.animation_timing]
    return dict(frames_per_iteration=settings.frames_per_iteration, animation_frames=frames,
                stride=settings.playback_stride, fit_frame_range=settings.fit_frame_range,
                animate=settings.result != "FINAL", animated_copy=settings.result == "BOTH",
                carry_attributes=settings.carry_attributes)


class WrapOperator:
    """What ``foil.wrap`` does, as a mixin: a class derived from a registered operator class breaks
    that class's registration in Blender, so a variant (a test probe) derives from this instead."""

    bl_options = {"UNDO"}   # not REGISTER: see the module docstring (redo)

    source: StringProperty(
        name="Source", default="", options={"SKIP_SAVE"},
        description="Name of the object to wrap; empty: the panel's Source, else the active object")

    @classmethod
    def poll(cls, context):
        """In the UI, refuse what cannot be wrapped (a camera, nothing selected), saying why in
        the tooltip (tests/blender/test_bl_errors.py::test_poll_refuses_what_cannot_be_wrapped)."""
        if not interactive():  # blender -b: ``source`` may name the object, which poll cannot
            return context.scene is not None and hasattr(context.scene, "foil")  # see
        if (problem := why_not_wrappable(context)) is not None:
            cls.poll_message_set(problem)
            return False
        return True

    # -- shared ---------------------------------------------------------------------------------
    def _say(self, kind: str, message: str) -> None:
        """``self.report``, also kept on the instance (what a modal run said, for tests/scripts)."""
        if not hasattr(self, "_messages"):
            self._messages = []
        self._messages.append((kind, message))
        self.report({kind}, message)

    def _new_job(self, context) -> WrapJob | None:
        settings = context.scene.foil
        try:
            source = resolve_source(context, self.source)
            others = extra_sources(context, source)
            params = props.params_from_settings(settings, [source, *others])  # Detail Size

            playback = {**playback_from_settings(settings), "extra_sources": others}
            job = WrapJob(context, source, params, playback=playback,
                          replace_previous=settings.replace_previous, extra_sources=others)
        except ValueError as exc:  # SourceError is one; the core raises ValueError for bad input
            self._say("ERROR", f"Foil: {exc}")
            return None
        self._say("INFO", f"Foil: wrapping {job.memory.describe()}")  # before it runs
        return job

    def _finished(self, job: WrapJob):
        level = "WARNING" if job.partial or not job.sim.converged else "INFO"
        message = "" if job.sim.converged or job.partial else f" ({job.sim.message})"
        self._say(level, f"Foil: {job.summary}{message}")
        return {"FINISHED"}

    def _fail(self, job: WrapJob, message: str, unexpected: bool = True):
        if unexpected:  # a bug, not bad input: keep the traceback for the console
            traceback.print_exc()
        job.stop(message)
        self._say("ERROR", f"Foil: {message}")
        return {"CANCELLED"}

    def _failed(self, job: WrapJob, exc: Exception):
        what = ("the simulation failed" if exc is job.stepper.error
                else "could not create the foil object" if job.building
                else "could not update the preview")
        return self._fail(job, f"{what}: {exc}")

    # -- to the end (scripts, background) -------------------------------------------------------
    def execute(self, context):
        job = self._new_job(context)
        if job is None:
            return {"CANCELLED"}
        try:
            job.run_to_end(context)
        except Exception as exc:
            return self._failed(job, exc)
        return self._finished(job)

    # -- interactive ----------------------------------------------------------------------------
    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        job = self._new_job(context)
        if job is None:
            return {"CANCELLED"}
        self._job = job
        try:
            job.start_ui(context, TIMER_INTERVAL)
        except Exception as exc:
            return self._fail(job, f"could not start the interactive wrap: {exc}")
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job: WrapJob | None = getattr(self, "_job", None)
        if job is None:
            return {"CANCELLED"}
        if job.state != "running":  # stopped from outside: file load, add-on disabled
            self._say("ERROR", f"Foil: the wrap was stopped: {job.stop_reason}")
            return {"CANCELLED"}
        if (event.type == "ESC" and event.value == "PRESS") or job.take_cancel_request():
            return self._cancel_run(context, job)
        if event.type != "TIMER":
            return {"PASS_THROUGH"}   # right-click menus, navigation, editing: all go on
        if job.stepper.result is None and (problem := job.source_problem()) is not None:
            return self._fail(job, problem, unexpected=False)
        try:
            made = job.tick(context, TICK_BUDGET)
        except Exception as exc:
            return self._failed(job, exc)
        return self._finished(job) if made else {"PASS_THROUGH"}

    def _cancel_run(self, context, job: WrapJob):
        """Esc: with On Cancel = Keep the foil so far is added on the next ticks (a second Esc
        drops it); otherwise the run ends at once, whatever step the worker is in."""
        if context.scene.foil.on_cancel == "KEEP" and job.iteration > 0 and not job.cancelling:
            job.cancel(context, keep=True)
            return {"RUNNING_MODAL"}
        job.cancel(context, keep=False)
        self._say("WARNING", "Foil: wrap cancelled, nothing was added")
        return {"CANCELLED"}

    def cancel(self, context):
        """Called by Blender when the modal run is ended from outside (e.g. a file is loaded)."""
        job: WrapJob | None = getattr(self, "_job", None)
        if job is not None:
            job.stop("the wrap was cancelled by Blender")


class FOIL_OT_wrap(WrapOperator, bpy.types.Operator):
    """Wrap the source in a closed foil that contracts onto its points, as a shape-key animation"""

    bl_idname = "foil.wrap"
    bl_label = "Wrap in Foil"


class FOIL_OT_cancel_wrap(bpy.types.Operator):
    """Stop the running wrap, as Esc does (On Cancel says whether its foil so far is kept)"""

    bl_idname = "foil.cancel_wrap"
    bl_label = "Cancel Wrap"
    bl_options = {"INTERNAL"}

    @classmethod
    def poll(cls, context):
        return bool(RUNNING)

    def execute(self, context):
        for running in list(RUNNING):
            running.request_cancel()   # the wrap's modal handler acts on it at its next event
        return {"FINISHED"}


classes = (FOIL_OT_wrap, FOIL_OT_cancel_wrap)
