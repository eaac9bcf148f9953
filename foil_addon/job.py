"""One wrap in progress: the simulation stepping in a worker thread, its source, the live preview
and the progress display.

The operator owns its ``WrapJob`` (``self._job``), so two wraps never share state. A ``Stepper``
steps the ``FoilSimulation`` and publishes the newest positions; interactively it runs in a worker
thread (NumPy and SciPy release the GIL in their heavy parts) and each timer tick only copies the
newest positions into the preview, the progress into the panel, and at the end writes the foil
object a few shape keys at a time, so the main thread never spends long in the add-on per tick
(tests/blender/test_bl_responsive.py). Scripts and ``blender -b`` run the same ``Stepper`` in the
caller's thread. bpy data is touched from the main thread only. ``RUNNING`` is only a weak
registry through which the ``load_pre`` handler and ``unregister`` can stop wraps that would
otherwise outlive their file or their add-on; it holds no run state of its own.
"""

from __future__ import annotations

import threading
import time
import weakref
from dataclasses import dataclass

import bpy
import numpy as np

from . import api, meshio
from .core import FoilParams, FoilSimulation
from .core.progress import ProgressEstimate

RUNNING: "weakref.WeakSet[WrapJob]" = weakref.WeakSet()
PRINT_INTERVAL = 2.0  # seconds between progress lines in background mode
PREVIEW_PROP = "foil_preview"  # marks the live preview object of a running wrap
STEPS_SHARE = 0.98    # of the progress bar: the steps; the rest is building the foil object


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


@dataclass(frozen=True)
class Snapshot:
    """What one step left, as the main thread may read it: nothing here is written again."""

    positions: np.ndarray      # (n, 3) cloud units (``sim.positions`` computes a new array)
    faces: np.ndarray          # (m, 3), a copy taken when the topology changed
    info: object               # the step's StepInfo
    fraction: float            # of the steps, from the ProgressEstimate
    eta: float | None          # seconds


class Stepper:
    """Steps ``sim`` to its end or until ``stop()``, publishing a ``Snapshot`` after each step,
    then makes the result (unless stopped without keeping). ``run()`` is the one code path: a
    worker thread's target in the UI, called directly by scripts and ``blender -b``."""

    def __init__(self, sim: FoilSimulation):
        self.sim = sim
        self.estimate = ProgressEstimate(sim.plan, sim.params.max_iterations,
                                         len(sim.cloud.points))
        self.result = None
        self.error: Exception | None = None
        self.ended = threading.Event()      # run() returned (result, error or stopped)
        self._keep = True
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._latest: Snapshot | None = None

    def run(self, on_step=None) -> None:
        sim, faces, faces_copy = self.sim, None, None
        try:
            while not sim.done and not self._stop.is_set():
                started = time.perf_counter()
                info = sim.step()
                self.estimate.update(info, time.perf_counter() - started)
                if sim.faces is not faces or info.topology_changed:
                    faces, faces_copy = sim.faces, sim.faces.copy()
                snap = Snapshot(sim.positions, faces_copy, info, self.estimate.fraction,
                                self.estimate.eta)
                with self._lock:
                    self._latest = snap
                if on_step is not None:
                    on_step(snap)
            if self._keep:
                self.result = sim.result()
        except Exception as exc:  # handed to the main thread, which reports it
            self.error = exc
        finally:
            self.ended.set()

    def stop(self, keep: bool) -> None:
        """No step starts after this one; ``keep``: make the result of the steps so far."""
        self._keep = keep
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def latest(self) -> Snapshot | None:
        with self._lock:
            return self._latest


class WrapJob:
    def __init__(self, context, source, params: FoilParams, *, playback: dict,
                 replace_previous: bool = False, extra_sources=()):
        points = api.points_from_objects([source, *extra_sources],  # SourceError
                                         context.evaluated_depsgraph_get())
        # ValueError naming the bad parameter, or saying how to fit the memory ceiling (before
        # anything big is allocated)
        self.sim = FoilSimulation(points, params, shape_keys=True)
        self.memory = self.sim.memory
        self.stepper = Stepper(self.sim)
        self.source = _Handle(source)
        self.scene = _Handle(context.scene)
        self.playback = dict(playback)
        self.replace_previous = replace_previous
        self.state = "running"          # running -> finished | stopped
        self.stop_reason = ""
        self.partial = False            # the foil is of a run cancelled with On Cancel = Keep
        self.progress = 0.0             # what the bar shows: never decreasing, 1.0 at the end
        self.foil = None                # the object made, once finished
        self.summary = ""
        self.started = time.perf_counter()
        self.timer = None
        self.thread: threading.Thread | None = None
        self._wm = None
        self._workspace = None
        self._preview: _Handle | None = None
        self._preview_faces = None      # the faces array the preview was built with
        self._shown: Snapshot | None = None
        self._build = None              # the generator writing the foil object, once started
        self._build_base = 0.0          # the progress when it started
        self._last_print = self.started
        self._cancel_requested = False
        RUNNING.add(self)

    @property
    def iteration(self) -> int:
        return self.sim.iteration

    # -- to the end, in this thread (scripts, background) ---------------------------------------
    def run_to_end(self, context):
        """Step to the end and add the foil; returns (object, summary line). Raises what failed."""
        self.stepper.run(on_step=self._print_progress if bpy.app.background else None)
        if self.stepper.error is not None:
            raise self.stepper.error
        self._build = self._building(context)
        for _ in self._build:
            pass
        return self.foil, self.summary

    def _print_progress(self, snap: Snapshot) -> None:
        if time.perf_counter() - self._last_print > PRINT_INTERVAL:
            self._last_print = time.perf_counter()
            print(self.status_text(snap, interactive=False), flush=True)

    # -- interactive ----------------------------------------------------------------------------
    def start_ui(self, context, interval: float) -> None:
        self._wm = context.window_manager
        self.timer = self._wm.event_timer_add(interval, window=context.window)
        self._wm.progress_begin(0.0, 1.0)
        self._workspace = context.workspace
        self._show_status(context, "Foil: starting (Esc to cancel)")
        self.thread = threading.Thread(target=self.stepper.run, name="foil-wrap", daemon=True)
        self.thread.start()

    def tick(self, context, budget: float) -> bool:
        """One timer tick: show the newest step, or write the next slices of the foil object
        for about ``budget`` seconds once the steps have ended. True when the foil is made."""
        if self._build is None:
            if not self.stepper.ended.is_set():
                self._show_newest(context)
                return False
            if self.stepper.error is not None:
                raise self.stepper.error
            self._build = self._building(context)
            self._build_base = self.progress
        deadline = time.perf_counter() + budget
        for fraction in self._build:
            self._set_progress(self._build_base + (1.0 - self._build_base) * fraction)
            if time.perf_counter() >= deadline:
                self._show_status(context, f"Foil: adding the foil, {self.progress:.0%}")
                return False
        return True

    def cancel(self, context, keep: bool) -> None:
        """Esc or the panel's Cancel: no step starts after the one running. ``keep``: the foil
        of the steps so far is added on the next ticks; else the run ends now."""
        if not keep:
            self.stop("cancelled by the user")
            return
        self.partial = not self.sim.done
        self.stepper.stop(keep=True)
        self._show_status(context, "Foil: cancelled; adding the foil so far after this step")

    @property
    def building(self) -> bool:
        """The steps have ended and the foil object is being written."""
        return self._build is not None

    @property
    def cancelling(self) -> bool:
        """Cancelled with the foil so far kept: it is being made."""
        return self.partial or self.stepper.stopping

    def request_cancel(self) -> None:
        """The panel's Cancel (``foil.cancel_wrap``): acted on at the operator's next event."""
        self._cancel_requested = True

    def take_cancel_request(self) -> bool:
        asked, self._cancel_requested = self._cancel_requested, False
        return asked

    def _show_newest(self, context) -> None:
        snap = self.stepper.latest()
        if snap is None or snap is self._shown:
            return
        self._shown = snap
        self._update_preview(context, snap)
        self._set_progress(STEPS_SHARE * snap.fraction)
        self._show_status(context, self.status_text(snap))

    def status_text(self, snap: Snapshot, interactive: bool = True) -> str:
        info, elapsed = snap.info, time.perf_counter() - self.started
        levels = self.stepper.estimate.levels
        if self.stepper.stopping:
            tail = "  (stopping after this step)"
        else:
            eta = "estimating" if snap.eta is None else f"~{_format_seconds(snap.eta)}"
            tail = f", ETA {eta}" + ("  (Esc to cancel)" if interactive else "")
        return (f"Foil: level {info.level + 1}/{levels}, iteration {info.iteration}, "
                f"max displacement {info.max_displacement:.3g}, {info.fixed_count} fixed, "
                f"{info.n_vertices} vertices, {_format_seconds(elapsed)}{tail}")

    def _set_progress(self, value: float) -> None:
        self.progress = max(self.progress, min(1.0, value))

    def _show_status(self, context, text: str) -> None:
        if self._workspace is not None:
            self._workspace.status_text_set(text)
        if self._wm is not None:
            self._wm.progress_update(self.progress)
            status = self._wm.foil_status
            status.running, status.progress, status.text = True, self.progress, text
        for area in getattr(context.screen, "areas", ()):
            if area.type == "VIEW_3D":
                area.tag_redraw()

    def _update_preview(self, context, snap: Snapshot) -> None:
        obj = self._preview.get(bpy.data.objects) if self._preview is not None else None
        if obj is None:  # first update, or the user deleted (or undid) the preview
            mesh = bpy.data.meshes.new(api.foil_name(self.source.name) + " (running)")
            obj = bpy.data.objects.new(mesh.name, mesh)
            obj[PREVIEW_PROP] = True
            (context.collection or context.scene.collection).objects.link(obj)
            self._preview, self._preview_faces = _Handle(obj), None
        if self._preview_faces is not snap.faces or len(obj.data.vertices) != len(snap.positions):
            meshio.write_geometry(obj.data, snap.positions, snap.faces)  # topology changed
            self._preview_faces = snap.faces
        else:
            meshio.write_positions(obj.data, snap.positions)

    def end_ui(self) -> None:
        """Remove timer, progress, status text and preview; safe to call more than once."""
        try:
            if self.timer is not None and self._wm is not None:
                self._wm.event_timer_remove(self.timer)
            if self._wm is not None:
                self._wm.progress_end()
                self._wm.foil_status.running = False
                self._wm.foil_status.progress = self.progress
                self._wm.foil_status.text = ""
            if self._workspace is not None:
                self._workspace.status_text_set(None)
        except ReferenceError:  # window manager or workspace already freed
            pass
        self.timer = self._wm = self._workspace = None
        self.drop_preview()
        RUNNING.discard(self)

    def drop_preview(self) -> None:
        """Remove the live preview object (the next tick draws a new one)."""
        preview = self._preview.get(bpy.data.objects) if self._preview is not None else None
        if preview is not None:
            api.remove_object(preview)
        self._preview = None
        self._shown = None

    def source_problem(self) -> str | None:
        """Why the run cannot go on (source deleted or renamed), or None."""
        if self.source.get(bpy.data.objects) is None:
            return (f"The source object '{self.source.name}' was deleted or renamed during the "
                    "wrap; the wrap was stopped and nothing was added.")
        return None

    # -- endings --------------------------------------------------------------------------------
    def _building(self, context):
        """Add the foil of the run in slices (a generator of the fraction built); at its end
        ``foil`` and ``summary`` are set and the preview and progress display are gone."""
        result = self.stepper.result
        source = self.source.get(bpy.data.objects)
        if self.replace_previous:
            api.remove_foils(self.source.name)
            yield 0.0
        obj = yield from api.foil_object_steps(
            context, result, api.foil_name(self.source.name),
            source_name=self.source.name if source is not None else None, **self.playback)
        self._set_progress(1.0)
        self.end_ui()
        self.state, self.foil = "finished", obj
        text = api.summary(result, obj, time.perf_counter() - self.started)
        if self.partial:
            text = f"cancelled at iteration {result.iterations}, kept {text}"
        scene = self.scene.get(bpy.data.scenes)
        if scene is not None:
            scene.foil.last_summary = text
        self.summary = text

    def stop(self, reason: str) -> None:
        """End the run without adding anything (file load, add-on disabled, error, Esc+discard):
        at once; a step the worker is in finishes in the background and is dropped."""
        if self.state != "running":
            return
        self.state, self.stop_reason = "stopped", reason
        self.stepper.stop(keep=False)
        if self._build is not None:
            self._build.close()   # removes what it built
            self._build = None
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
