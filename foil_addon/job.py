"""One wrap in progress: the simulation, its source, the live preview and the progress display.

The operator owns its ``WrapJob`` (``self._job``), so two wraps never share state. ``RUNNING`` is
only a weak registry through which the ``load_pre`` handler and ``unregister`` can stop wraps that
would otherwise outlive their file or their add-on; it holds no run state of its own.
"""

from __future__ import annotations

import time
import weakref

import bpy

from . import api, meshio
from .core import FoilParams, FoilSimulation

RUNNING: "weakref.WeakSet[WrapJob]" = weakref.WeakSet()
PRINT_INTERVAL = 2.0  # seconds between progress lines in background mode
PREVIEW_PROP = "foil_preview"  # marks the live preview object of a running wrap


def _format_seconds(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class _Handle:
    """A data-block found again by name and session uid (survives undo; detects delete/rename)."""

    def __init__(self, idblock):
        self.name, self.uid = idblock.name, idblock.session_uid

    def get(self, collection):
        found = collection.get(self.name)
        return found if found is not None and found.session_uid == self.uid else None


class WrapJob:
    def __init__(self, context, source, params: FoilParams, *, playback: dict,
                 replace_previous: bool = False, extra_sources=()):
        points = api.points_from_objects([source, *extra_sources],  # SourceError
                                         context.evaluated_depsgraph_get())
        # ValueError naming the bad parameter, or saying how to fit the memory ceiling (before
        # anything big is allocated)
        self.sim = FoilSimulation(points, params, shape_keys=True)
        self.estimate = self.sim.memory
        self.source = _Handle(source)
        self.scene = _Handle(context.scene)
        self.playback = dict(playback)
        self.replace_previous = replace_previous
        self.state = "running"          # running -> finished | stopped
        self.stop_reason = ""
        self.info = None                # last StepInfo
        self.started = time.perf_counter()
        self.timer = None
        self._wm = None
        self._workspace = None
        self._preview: _Handle | None = None
        self._preview_faces = -1
        self._last_print = self.started
        RUNNING.add(self)

    # -- stepping -------------------------------------------------------------------------------
    def advance(self, budget: float):
        """Step until ``budget`` seconds are used (at least one step) or the run is done."""
        deadline = time.perf_counter() + budget
        while not self.sim.done:
            self.info = self.sim.step()
            if time.perf_counter() >= deadline:
                break
        return self.info

    def run_to_end(self) -> None:
        for self.info in self.sim.steps():
            if bpy.app.background and time.perf_counter() - self._last_print > PRINT_INTERVAL:
                self._last_print = time.perf_counter()
                print(self.status_text(interactive=False), flush=True)

    def source_problem(self) -> str | None:
        """Why the run cannot go on (source deleted or renamed), or None."""
        if self.source.get(bpy.data.objects) is None:
            return (f"The source object '{self.source.name}' was deleted or renamed during the "
                    "wrap; the wrap was stopped and nothing was added.")
        return None

    # -- progress -------------------------------------------------------------------------------
    def progress(self) -> float:
        total = self.sim.params.max_iterations
        return 1.0 if self.sim.done else min(1.0, self.sim.iteration / max(1, total))

    def status_text(self, interactive: bool = True) -> str:
        sim, info = self.sim, self.info
        elapsed = time.perf_counter() - self.started
        total = sim.params.max_iterations
        eta = ""
        if sim.iteration and not sim.done:
            bound = "<= " if total >= sim.params.max_iterations else "~"
            eta = f", ETA {bound}{_format_seconds(elapsed / sim.iteration * (total - sim.iteration))}"
        move = f"{info.max_displacement:.3g}" if info is not None else "-"
        fixed = info.fixed_count if info is not None else 0
        return (f"Foil: iteration {sim.iteration}/{total}, level {sim.level_index}, "
                f"max displacement {move}, {fixed} fixed, {len(sim.positions)} vertices, "
                f"{_format_seconds(elapsed)}{eta}" + ("  (Esc to cancel)" if interactive else ""))

    # -- interactive display --------------------------------------------------------------------
    def start_ui(self, context, interval: float) -> None:
        self._wm = context.window_manager
        self.timer = self._wm.event_timer_add(interval, window=context.window)
        self._wm.progress_begin(0.0, 1.0)
        self._workspace = context.workspace
        self.update_ui(context)

    def update_ui(self, context) -> None:
        self._update_preview(context)
        text = self.status_text()
        if self._workspace is not None:
            self._workspace.status_text_set(text)
        if self._wm is not None:
            self._wm.progress_update(self.progress())
            status = self._wm.foil_status
            status.running, status.progress, status.text = True, self.progress(), text
        for area in getattr(context.screen, "areas", ()):
            if area.type == "VIEW_3D":
                area.tag_redraw()

    def _update_preview(self, context) -> None:
        obj = self._preview.get(bpy.data.objects) if self._preview is not None else None
        positions, faces = self.sim.positions, self.sim.faces
        if obj is None:  # first update, or the user deleted (or undid) the preview
            mesh = bpy.data.meshes.new(api.foil_name(self.source.name) + " (running)")
            obj = bpy.data.objects.new(mesh.name, mesh)
            obj[PREVIEW_PROP] = True
            (context.collection or context.scene.collection).objects.link(obj)
            self._preview, self._preview_faces = _Handle(obj), -1
        if self._preview_faces != len(faces) or len(obj.data.vertices) != len(positions):
            meshio.write_geometry(obj.data, positions, faces)  # topology changed: rebuild
            self._preview_faces = len(faces)
        else:
            meshio.write_positions(obj.data, positions)

    def end_ui(self) -> None:
        """Remove timer, progress, status text and preview; safe to call more than once."""
        try:
            if self.timer is not None and self._wm is not None:
                self._wm.event_timer_remove(self.timer)
            if self._wm is not None:
                self._wm.progress_end()
                self._wm.foil_status.running = False
                self._wm.foil_status.text = ""
            if self._workspace is not None:
                self._workspace.status_text_set(None)
        except ReferenceError:  # window manager or workspace already freed
            pass
        self.timer = self._wm = self._workspace = None
        self.drop_preview()
        RUNNING.discard(self)

    def drop_preview(self) -> None:
        """Remove the live preview object (the next ``update_ui`` draws a new one)."""
        preview = self._preview.get(bpy.data.objects) if self._preview is not None else None
        if preview is not None:
            api.remove_object(preview)
        self._preview = None

    # -- endings --------------------------------------------------------------------------------
    def finish(self, context, *, partial: bool = False):
        """Add the foil of the run (so far, if ``partial``); returns (object, summary line)."""
        self.end_ui()
        self.state = "finished"
        result = self.sim.result()
        source = self.source.get(bpy.data.objects)
        if self.replace_previous:
            api.remove_foils(self.source.name)
        obj = api.create_foil_object(context, result, api.foil_name(self.source.name),
                                     source_name=self.source.name if source is not None else None,
                                     **self.playback)
        text = api.summary(result, obj, time.perf_counter() - self.started)
        if partial:
            text = f"cancelled at iteration {result.iterations}, kept {text}"
        scene = self.scene.get(bpy.data.scenes)
        if scene is not None:
            scene.foil.last_summary = text
        return obj, text

    def stop(self, reason: str) -> None:
        """End the run without adding anything (file load, add-on disabled, error, Esc+discard)."""
        if self.state != "running":
            return
        self.state, self.stop_reason = "stopped", reason
        self.end_ui()


def stop_all(reason: str) -> int:
    """Stop every running wrap cleanly; returns how many were stopped."""
    jobs = list(RUNNING)
    for job in jobs:
        job.stop(reason)
        print(f"Foil: stopped the wrap of '{job.source.name}': {reason}")
    return len(jobs)


def drop_previews() -> None:
    """Remove the preview of every running wrap (before a save: previews are never saved)."""
    for job in list(RUNNING):
        job.drop_preview()


def remove_orphan_previews() -> int:
    """Remove preview objects that no running wrap owns (saved by an autosave or a crash)."""
    owned = {j._preview.uid for j in RUNNING if j._preview is not None}
    stale = [o for o in bpy.data.objects if PREVIEW_PROP in o and o.session_uid not in owned]
    for obj in stale:
        api.remove_object(obj)
    return len(stale)
