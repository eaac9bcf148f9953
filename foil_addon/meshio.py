"""NumPy arrays in and out of Blender meshes, shape keys and F-curves, in bulk.

Every write is one ``foreach_set`` of a flat, C-contiguous array of the type Blender stores
(float32 coordinates, int32 indices), never a Python loop over vertices: that is what keeps 200
shape keys of a 100,000-vertex foil well under a second each (see bench/bench_shapekeys.py).
"""

from __future__ import annotations

import bpy
import numpy as np


def _flat(array, dtype) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=dtype).reshape(-1)


def _set_attribute_or(mesh, attribute: str, field: str, collection, prop: str, flat) -> None:
    """Write ``flat`` into the mesh's own attribute array when it has one (Blender 4: ``position``,
    ``.corner_vert``): about 100 times faster than through ``vertices``/``loops`` at 16k
    vertices (13 ms against 0.1 ms here), which keeps a modal wrap's ticks short."""
    found = mesh.attributes.get(attribute)
    if found is not None:
        found.data.foreach_set(field, flat)
    else:
        collection.foreach_set(prop, flat)


def write_geometry(mesh, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Replace ``mesh``'s geometry with triangles ``faces`` (m, 3) over ``vertices`` (n, 3)."""
    vertices = np.asarray(vertices)
    faces = np.asarray(faces)
    n, m = len(vertices), len(faces)
    if faces.size and (faces.min() < 0 or faces.max() >= n):
        raise ValueError(f"face indices out of range for {n} vertices")
    mesh.clear_geometry()
    mesh.vertices.add(n)
    mesh.loops.add(3 * m)
    mesh.polygons.add(m)
    _set_attribute_or(mesh, "position", "vector", mesh.vertices, "co", _flat(vertices, np.float32))
    _set_attribute_or(mesh, ".corner_vert", "value", mesh.loops, "vertex_index",
                      _flat(faces, np.int32))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * m, 3, dtype=np.int32))
    if not bpy.types.MeshPolygon.bl_rna.properties["loop_total"].is_readonly:  # before 4.0
        mesh.polygons.foreach_set("loop_total", np.full(m, 3, dtype=np.int32))
    mesh.update(calc_edges=True)


def write_positions(mesh, vertices: np.ndarray) -> None:
    """Move ``mesh``'s vertices (same count) to ``vertices`` (n, 3)."""
    _set_attribute_or(mesh, "position", "vector", mesh.vertices, "co", _flat(vertices, np.float32))
    mesh.update()


def read_positions(mesh) -> np.ndarray:
    buf = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", buf)
    return buf.reshape(-1, 3)


def read_faces(mesh) -> np.ndarray:
    """(m, 3) int64 triangles of an all-triangle mesh."""
    buf = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", buf)
    return buf.reshape(-1, 3).astype(np.int64)


def write_shape_keys(obj, frames: np.ndarray, names: list[str], key_name: str,
                     basis_name: str = "Basis"):
    """Absolute shape keys: a Basis holding the mesh's own coordinates, then one key per frame.

    Key ``i`` (the Basis is key 0, ``frames[i - 1]`` is key i) is reached at ``eval_time = 10 * i``,
    Blender's spacing for absolute keys. Every key's value is set to 0.0 explicitly (new keys start
    at 1.0 in Blender 5), which matters only if the user switches the key to relative.
    """
    for _ in shape_key_steps(obj, frames, names, key_name, basis_name):
        pass
    return obj.data.shape_keys


def shape_key_steps(obj, frames: np.ndarray, names: list[str], key_name: str,
                    basis_name: str = "Basis"):
    """``write_shape_keys`` one key at a time, yielding how many frames are written after each, so
    a modal wrap spreads them over timer ticks (tests/blender/test_bl_responsive.py)."""
    basis = obj.shape_key_add(name=basis_name, from_mix=False)
    basis.value = 0.0
    key = obj.data.shape_keys
    key.name = key_name
    key.use_relative = False
    yield 0
    for done, (frame, name) in enumerate(zip(frames, names), 1):
        block = obj.shape_key_add(name=name, from_mix=False)
        block.points.foreach_set("co", _flat(frame, np.float32))
        block.value = 0.0
        yield done


def _fcurves_of(anim_data):
    """The F-curve collection of ``anim_data``'s action (slotted actions in 4.4+, legacy before)."""
    action = anim_data.action
    slot = getattr(anim_data, "action_slot", None)
    if slot is not None:
        from bpy_extras import anim_utils
        channelbag = anim_utils.action_get_channelbag_for_slot(action, slot)
        if channelbag is not None:
            return channelbag.fcurves
    return action.fcurves


def animate_property(owner, data_path: str, frames: np.ndarray, values: np.ndarray, action_name: str):
    """One F-curve on ``owner.data_path`` with LINEAR keyframes (frames[i], values[i]), in bulk."""
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    setattr(owner, data_path, float(values[0]))
    owner.keyframe_insert(data_path, frame=float(frames[0]))  # creates action (and slot) the supported way
    anim = owner.animation_data
    anim.action.name = action_name
    fcurve = _fcurves_of(anim).find(data_path)
    points = fcurve.keyframe_points
    points.add(len(frames) - 1)
    co = np.empty(2 * len(frames), dtype=np.float32)
    co[0::2], co[1::2] = frames, values
    for prop in ("co", "handle_left", "handle_right"):
        points.foreach_set(prop, co)
    linear = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
    points.foreach_set("interpolation", np.full(len(frames), linear, dtype=np.int32))
    fcurve.update()
    return fcurve


def write_vertex_group(obj, name: str, mask: np.ndarray):
    """Vertex group ``name`` with weight 1 on the vertices where ``mask`` is true."""
    group = obj.vertex_groups.get(name) or obj.vertex_groups.new(name=name)
    indices = np.flatnonzero(np.asarray(mask)).tolist()
    if indices:
        group.add(indices, 1.0, "REPLACE")
    return group


_ATTRIBUTE_FIELDS = {"FLOAT": ("value", np.float32), "INT": ("value", np.int32),
                     "BOOLEAN": ("value", bool), "FLOAT_VECTOR": ("vector", np.float32),
                     "FLOAT_COLOR": ("color", np.float32), "BYTE_COLOR": ("color", np.float32)}


def write_attribute(mesh, name: str, values: np.ndarray, kind: str = "FLOAT", domain: str = "POINT"):
    """A generic attribute ``name`` of type ``kind`` on ``domain``, filled from ``values``."""
    if (old := mesh.attributes.get(name)) is not None:
        mesh.attributes.remove(old)
    attribute = mesh.attributes.new(name=name, type=kind, domain=domain)
    field, dtype = _ATTRIBUTE_FIELDS[kind]
    attribute.data.foreach_set(field, _flat(values, dtype))
    return attribute
