"""Python API for scripts; the operator and the command line are built on it.

    import bpy
    from foil_addon import api                      # bl_ext.<repo>.foil.foil_addon when installed
    from foil_addon.core import FoilParams
    obj, result = api.wrap_object(bpy.data.objects["Cloud"], FoilParams(pressure=2.0))

    # or in two steps, with your own loop over FoilSimulation:
    points = api.points_from_object(src, bpy.context.evaluated_depsgraph_get())
    result = foil_addon.core.wrap(points, params)
    obj = api.create_foil_object(bpy.context, result, "Cloud_foil", frames_per_iteration=0.5)

The foil object: a triangle mesh whose own coordinates (and Basis shape key) are the final foil,
plus one absolute shape key per recorded state played back (``iteration_00000`` = the initial
sphere is key 1 at ``eval_time = 10``, key i at ``10 * i``), animated by one LINEAR F-curve on
``eval_time`` so the scene's frame range plays the contraction and ends on the final foil, which is
also what scripts see without evaluating the animation; vertices held
on cloud points are in the vertex group ``foil_fixed``; per-vertex diagnostics are attributes
(``foil_displacement``: movement in the last recorded step, ``foil_travel``: distance from the
start, ``foil_snapped_point``: index of the cloud point a vertex is fixed to or -1); the custom
property ``foil_source`` points to the source object (an ID pointer: renaming is safe). The foil
has its source's object transform, its vertices in the source's local space, as a modifier's
result would (tests/blender/test_bl_wrap.py::test_paper_box).
"""

from __future__ import annotations

import json
import math

import bpy
import numpy as np

from . import attributes, finalize, meshio
from .core import FoilParams, WrapResult, wrap
from .source import SourceError, points_from_object, points_from_objects

__all__ = ["FIXED_GROUP", "SOURCE_PROP", "SourceError", "create_foil_object", "foil_name",
           "foil_object_steps", "foils_of",
           "is_foil", "keyframe_times", "source_of", "playback_indices", "points_from_object", "points_from_objects",
           "remove_foils", "remove_object",
           "summary", "wrap_object"]

SOURCE_PROP = "foil_source"
FOIL_MARK = "foil_iterations"  # every foil object has it (its iteration count)
FIXED_GROUP = "foil_fixed"
EVAL_TIME_STEP = 10.0  # Blender's eval_time distance between consecutive absolute shape keys


def foil_name(source_name: str) -> str:
    return f"{source_name}_foil"


def playback_indices(iterations: np.ndarray, stride: int = 1) -> np.ndarray:
    """Recorded frames that become shape keys: one per distinct iteration (the last one recorded,
    e.g. after a subdivision), every ``stride``-th of them, always the first and the last."""
    iterations = np.asarray(iterations)
    if len(iterations) == 0:
        return np.zeros(0, dtype=np.int64)
    last_of_each = np.flatnonzero(np.append(iterations[1:] != iterations[:-1], True))
    chosen = last_of_each[::max(1, int(stride))]
    if chosen[-1] != last_of_each[-1]:
        chosen = np.append(chosen, last_of_each[-1])
    return chosen


def keyframe_times(iterations: np.ndarray, frame_start: int, frames_per_iteration: float):
    """Scene frame of each key, proportional to its iteration, the last one on a whole frame.

    Returns (times, frame_end). The span is ``round(iterations * frames_per_iteration)`` frames, at
    least one, so the animation exactly fills ``frame_start..frame_end``.
    """
    iterations = np.asarray(iterations, dtype=np.float64)
    if len(iterations) < 2 or iterations[-1] <= iterations[0]:
        return np.full(len(iterations), float(frame_start)), int(frame_start)
    span = max(1, int(round((iterations[-1] - iterations[0]) * frames_per_iteration)))
    times = frame_start + (iterations - iterations[0]) / (iterations[-1] - iterations[0]) * span
    return times, int(frame_start) + span


def _collection_and_scene(context_or_collection, scene):
    if isinstance(context_or_collection, bpy.types.Collection):
        return context_or_collection, scene or bpy.context.scene, None
    context = context_or_collection if context_or_collection is not None else bpy.context
    scene = scene or context.scene
    collection = getattr(context, "collection", None) or scene.collection
    return collection, scene, getattr(context, "view_layer", None)


def _json_params(params: FoilParams | None) -> str:
    if params is None:
        return "{}"
    clean = {k: (float(v) if isinstance(v, (float, np.floating)) else v)
             for k, v in params.as_dict().items()}
    return json.dumps(clean, sort_keys=True)


def _to_local(matrix):
    """A function taking world (n, 3) points into ``matrix``'s space (float32), or None when the
    matrix is the identity or cannot be inverted (the foil then stays in world space)."""
    m = np.asarray(matrix, dtype=np.float64)
    if np.allclose(m, np.eye(4)) or not np.isfinite(m).all() or abs(np.linalg.det(m[:3, :3])) < 1e-12:
        return None
    inverse = np.linalg.inv(m)
    return lambda points: (np.asarray(points, dtype=np.float64) @ inverse[:3, :3].T
                           + inverse[:3, 3]).astype(np.float32)


def _fill_foil_object(obj, result, scene, *, animate, chosen, iterations, frames, frame_start,
                      frames_per_iteration, animation_frames, fit_frame_range, to_local):
    """Fill ``obj`` in slices (the mesh, each shape key, the rest); yields the fraction done."""
    mesh, name = obj.data, obj.name
    slices = len(chosen) + 4
    local = to_local if to_local is not None else (lambda points: np.asarray(points, np.float32))
    # float32 first, as the frames are: the final key and the mesh then match to the last bit
    meshio.write_geometry(mesh, local(np.asarray(result.vertices, np.float32)), result.faces)
    yield 1 / slices
    if animate:
        start = scene.frame_start if frame_start is None else int(frame_start)
        names = [f"iteration_{int(it):05d}" for it in iterations[chosen]]
        for done in meshio.shape_key_steps(obj, (local(frames[i]) for i in chosen), names,
                                           key_name=f"{name}_keys"):
            yield (2 + done) / slices
        key = mesh.shape_keys
        if animation_frames is not None:
            span = max(1.0, float(iterations[chosen][-1] - iterations[chosen][0]))
            frames_per_iteration = max(1, int(animation_frames)) / span
        times, end = keyframe_times(iterations[chosen], start, frames_per_iteration)
        meshio.animate_property(key, "eval_time", times,
                                EVAL_TIME_STEP * np.arange(1, len(chosen) + 1),
                                action_name=f"{name}_contraction")
        if fit_frame_range:
            scene.frame_start, scene.frame_end = start, max(end, start + 1)
            scene.frame_set(end)
        yield (slices - 2) / slices

    fixed = np.asarray(result.fixed, dtype=bool)
    meshio.write_vertex_group(obj, FIXED_GROUP, fixed)
    last = frames[-1] if len(frames) else np.asarray(result.vertices, dtype=np.float32)
    before = frames[-2] if len(frames) >= 2 else last
    first = frames[0] if len(frames) else last
    meshio.write_attribute(mesh, "foil_displacement", np.linalg.norm(last - before, axis=1))
    meshio.write_attribute(mesh, "foil_travel", np.linalg.norm(last - first, axis=1))
    snapped = result.snapped_point if result.snapped_point is not None else np.full(len(fixed), -1)
    meshio.write_attribute(mesh, "foil_snapped_point", snapped, kind="INT")
    obj[FOIL_MARK] = int(result.iterations)
    obj["foil_converged"] = bool(result.converged)
    obj["foil_collapses"] = int(result.collapses)
    obj["foil_edge_flips"] = int(result.edge_flips)
    obj["foil_message"] = str(result.message)
    obj["foil_params"] = _json_params(result.params)


def _carry_attributes(obj, result, sources) -> None:
    """Colours are a nicety: a source that went away or changed during a run costs them (said in
    the object's foil_message), never the foil."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    try:
        cloud = points_from_objects(sources, depsgraph)
        attributes.carry(obj, sources, cloud, np.asarray(result.vertices, dtype=np.float64),
                         depsgraph)
    except (ValueError, ReferenceError, RuntimeError, KeyError) as exc:
        obj["foil_message"] = f"{obj.get('foil_message', '')}; colours not carried: {exc}".lstrip("; ")


def _select_only(obj, view_layer) -> None:
    """Make ``obj`` the selected active object, unless the active one is in Edit (or another
    non-Object) mode: switching the active object would strand it there."""
    active = view_layer.objects.active
    if active is not None and active.mode != "OBJECT":
        return
    try:  # syncs the view layer without view_layer.update()'s evaluation of the new object
        obj.select_set(True, view_layer=view_layer)   # (15-75 ms at 16k vertices, 200 keys)
    except RuntimeError:  # not in the view layer (its collection is excluded): not selectable
        return
    for other in view_layer.objects:
        if other != obj and other.select_get(view_layer=view_layer):
            other.select_set(False, view_layer=view_layer)
    view_layer.objects.active = obj


def create_foil_object(context_or_collection, result: WrapResult, name: str, **options):
    """Add one mesh object for ``result`` (world-space) and return it (see the module docstring).

    ``context_or_collection``: a Context (the object goes into its collection, becomes active and
    selected) or a Collection (``scene`` then gives the frame range; default the context's scene).
    ``source`` (or ``source_name``, looked up now) is the wrapped object: the foil points to it
    and takes its transform (``matrix`` overrides; default the source's ``matrix_world``).
    Playback starts at ``frame_start`` (default the scene's start) and lasts ``animation_frames``
    frames, or ``frames_per_iteration`` per simulation iteration when that is None;
    ``fit_frame_range`` sets the scene's frame range to it and goes to its end (the panel's
    default leaves the timeline alone). ``stride`` keeps every n-th frame as a
    shape key; ``animate=False`` writes the final state only, without shape keys;
    ``animated_copy`` keeps the object final and the animation on a copy that exporters never see
    (``finalize.apply_final_shape``). ``carry_attributes`` gives each vertex the colours and
    other point attributes of its nearest point of ``source`` and ``extra_sources``.
    (The keywords of ``foil_object_steps``, which this runs to the end.)
    """
    steps = foil_object_steps(context_or_collection, result, name, **options)
    while True:
        try:
            next(steps)
        except StopIteration as end:
            return end.value


def foil_object_steps(context_or_collection, result: WrapResult, name: str, *,
                      frames_per_iteration: float = 0.25, animation_frames: int | None = None,
                      stride: int = 1, frame_start=None, fit_frame_range: bool = True,
                      source=None, source_name: str | None = None, matrix=None,
                      animate: bool = True, animated_copy: bool = False,
                      carry_attributes: bool = True, extra_sources=(), scene=None):
    """``create_foil_object`` in slices a modal wrap spreads over timer ticks: a generator that
    yields the fraction built after each slice (the mesh, one shape key, ...) and returns the
    object; closed early (or failing), it removes what it built
    (tests/blender/test_bl_modal.py::test_writing_the_foil_failing_midway_leaves_nothing)."""
    collection, scene, view_layer = _collection_and_scene(context_or_collection, scene)
    if source is None and source_name is not None:
        source = bpy.data.objects.get(source_name)
    if matrix is None and source is not None:
        matrix = source.matrix_world
    to_local = _to_local(matrix) if matrix is not None else None
    frames = np.asarray(result.frames)
    iterations = np.asarray(result.stats.get("iteration", np.arange(len(frames))))
    animate = animate and len(frames) >= 2
    chosen = playback_indices(iterations, stride) if animate else np.zeros(0, dtype=np.int64)

    mesh = bpy.data.meshes.new(name)
    obj = bpy.data.objects.new(name, mesh)
    try:
        yield from _fill_foil_object(obj, result, scene, animate=animate, chosen=chosen,
                                     iterations=iterations, frames=frames,
                                     frame_start=frame_start,
                                     frames_per_iteration=frames_per_iteration,
                                     animation_frames=animation_frames,
                                     fit_frame_range=fit_frame_range, to_local=to_local)
        if carry_attributes and source is not None:
            yield (len(chosen) + 3) / (len(chosen) + 4)
            _carry_attributes(obj, result, [source, *extra_sources])
        if to_local is not None:
            obj.matrix_world = matrix.copy() if hasattr(matrix, "copy") else matrix
        collection.objects.link(obj)
    except BaseException:  # never leave a half-built object behind (GeneratorExit included)
        try:
            remove_object(obj)
        except ReferenceError:  # an undo between two slices freed it already
            pass
        raise
    if source is not None:
        obj[SOURCE_PROP] = source  # an ID pointer: follows renames
    if animated_copy and finalize.is_animated_foil(obj):
        finalize.apply_final_shape(obj, scene, keep_animation=True)
    if view_layer is not None:
        _select_only(obj, view_layer)
    return obj


def is_foil(obj) -> bool:
    return obj is not None and FOIL_MARK in obj


def source_of(foil):
    """The object ``foil`` was made from, or None (also reads the names older files stored)."""
    value = foil.get(SOURCE_PROP) if foil is not None else None
    if isinstance(value, str):
        return bpy.data.objects.get(value)
    return value if isinstance(value, bpy.types.Object) else None


def foils_of(source) -> list:
    """Foil objects made from ``source`` (an object, or the name of one)."""
    if isinstance(source, str):
        source = bpy.data.objects.get(source)
    if source is None:
        return []
    return [o for o in bpy.data.objects if o != source and source_of(o) == source]


def remove_object(obj) -> None:
    """Delete ``obj`` and its mesh and shape-key action when nothing else uses them."""
    mesh = obj.data if obj.type == "MESH" else None
    key = mesh.shape_keys if mesh is not None else None
    action = key.animation_data.action if key is not None and key.animation_data else None
    bpy.data.objects.remove(obj)
    if mesh is not None and mesh.users == 0:
        bpy.data.meshes.remove(mesh)
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)


def remove_foils(source) -> int:
    """Delete every foil made from ``source`` (an object or a name); returns how many."""
    foils = foils_of(source)
    for obj in foils:
        remove_object(obj)
    return len(foils)


def wrap_object(obj, params: FoilParams | None = None, *, context=None, name: str | None = None,
                replace_previous: bool = False, depsgraph=None, callback=None, extra_sources=(),
                **playback):
    """Wrap ``obj`` (and ``extra_sources`` with it, as one cloud) to the end and add its foil,
    in ``obj``'s frame; returns (foil object, WrapResult).

    ``playback`` takes ``create_foil_object``'s keywords (frames_per_iteration, stride, ...).
    Raises SourceError or ValueError with a message for the user.
    """
    context = context if context is not None else bpy.context
    depsgraph = depsgraph if depsgraph is not None else context.evaluated_depsgraph_get()
    points = points_from_objects([obj, *extra_sources], depsgraph)
    result = wrap(points, params, callback=callback)
    if replace_previous:
        remove_foils(obj)
    foil = create_foil_object(context, result, name or foil_name(obj.name), source=obj,
                              extra_sources=extra_sources, **playback)
    return foil, result


def summary(result: WrapResult, obj, elapsed: float | None = None) -> str:
    """One line for the report and the panel."""
    keys = len(obj.data.shape_keys.key_blocks) if obj.data.shape_keys else 0
    took = f" in {elapsed:.1f} s" if elapsed is not None and math.isfinite(elapsed) else ""
    state = "converged" if result.converged else "not converged"
    return (f"'{obj.name}': {len(result.vertices)} vertices, {int(result.fixed.sum())} fixed, "
            f"{result.iterations} iterations ({state}){took}, {keys} shape keys")
