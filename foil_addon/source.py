"""Points to wrap, from Blender objects: what the viewport shows, in world space, never modified.

The geometry is the depsgraph's evaluated one: modifiers and geometry nodes applied, every mesh
and point cloud component, and instances realized (a Distribute Points + Instance on Points setup
gives the instanced points). In Edit Mode the edit mesh is read as it is on screen, without
writing it back to the object. Coordinates are read with ``foreach_get`` and transformed in
float64 (tests/blender/test_bl_source.py).
"""

from __future__ import annotations

import bpy
import numpy as np

MIN_POINTS = 4
SOURCE_TYPES = {"MESH", "POINTCLOUD"}
_MAX_DEPTH = 8   # nested instances deeper than this are ignored (Blender's own limit is similar)


class SourceError(ValueError):
    """The object cannot be wrapped; the message says why, in words for the user."""


def source_problem(obj) -> str | None:
    """Why ``obj`` cannot be a source (before any evaluation), or None."""
    if obj is None:
        return ("No object to wrap: select a mesh or point cloud object, or pick one as Source "
                "in the Foil panel.")
    try:
        name, kind = obj.name, obj.type
    except ReferenceError:
        return "The source object was deleted."
    if kind not in SOURCE_TYPES:
        return (f"'{name}' is a {kind.lower().replace('_', ' ')} object; Foil wraps mesh and "
                "point cloud objects.")
    return None


def _positions(data, count: int) -> np.ndarray:
    buf = np.empty(count * 3, dtype=np.float32)
    attr = data.attributes.get("position")
    if attr is not None and len(attr.data) == count:
        attr.data.foreach_get("vector", buf)
    else:  # meshes before the generic attribute API
        data.vertices.foreach_get("co", buf)
    return buf.reshape(count, 3).astype(np.float64)


def _instances(geometry) -> list[tuple[object, np.ndarray]]:
    """[(reference, (k, 4, 4) transforms)] of a geometry set's instances, column-major as stored."""
    cloud = geometry.instances_pointcloud() if hasattr(geometry, "instances_pointcloud") else None
    if cloud is None or not len(cloud.points):
        return []
    n = len(cloud.points)
    transforms = np.empty(n * 16, dtype=np.float32)
    cloud.attributes["instance_transform"].data.foreach_get("value", transforms)
    index = np.zeros(n, dtype=np.int32)
    if (attr := cloud.attributes.get(".reference_index")) is not None:
        attr.data.foreach_get("value", index)
    transforms = transforms.reshape(n, 4, 4).astype(np.float64)  # row i = column i of the matrix
    return [(ref, transforms[index == i]) for i, ref in enumerate(geometry.instance_references())
            if (index == i).any()]


def _reference_geometries(ref, depsgraph) -> list[tuple[object, np.ndarray | None]]:
    """(geometry set or edit-mode object, its 4x4 offset or None) of one instance reference."""
    if isinstance(ref, bpy.types.Object):
        return [(ref.evaluated_get(depsgraph).evaluated_geometry(), None)]
    if isinstance(ref, bpy.types.Collection):
        offset = np.eye(4)
        offset[:3, 3] = -np.asarray(ref.instance_offset)
        return [(o.evaluated_get(depsgraph).evaluated_geometry(),
                 offset @ np.array(o.matrix_world)) for o in ref.all_objects]
    return [(ref, None)]


def _geometry_points(geometry, depsgraph, edit_mesh=None, depth: int = 0) -> list[np.ndarray]:
    """Point arrays of a geometry set in its own space: mesh, point cloud, realized instances."""
    chunks = []
    if edit_mesh is not None:   # the mesh component of an object in Edit Mode, as on screen
        chunks.append(edit_mesh)
    elif geometry.mesh is not None and len(geometry.mesh.vertices):
        chunks.append(_positions(geometry.mesh, len(geometry.mesh.vertices)))
    cloud = geometry.pointcloud
    if cloud is not None and len(cloud.points):
        chunks.append(_positions(cloud, len(cloud.points)))
    if depth >= _MAX_DEPTH:
        return chunks
    for ref, transforms in _instances(geometry):
        for sub, offset in _reference_geometries(ref, depsgraph):
            for local in _geometry_points(sub, depsgraph, depth=depth + 1):
                if offset is not None:
                    local = local @ offset[:3, :3].T + offset[:3, 3]
                # transforms are stored transposed: x_world = x @ T[:3, :3] + T[3, :3]
                chunks.append((local[None] @ transforms[:, :3, :3]
                               + transforms[:, None, 3, :3]).reshape(-1, 3))
    return chunks


def _edit_mesh_points(obj_eval) -> np.ndarray:
    """The evaluated mesh of an object in Edit Mode (its depsgraph mesh wraps the edit mesh and
    lists no vertices; ``to_mesh`` gives what the viewport draws)."""
    mesh = obj_eval.to_mesh()
    try:
        return _positions(mesh, len(mesh.vertices)) if len(mesh.vertices) else np.zeros((0, 3))
    finally:
        obj_eval.to_mesh_clear()


def local_points(obj, depsgraph) -> np.ndarray:
    """(N, 3) float64 points of ``obj``'s evaluated geometry in its own (object) space."""
    obj_eval = obj.evaluated_get(depsgraph)
    edit = _edit_mesh_points(obj_eval) if obj.type == "MESH" and obj.mode == "EDIT" else None
    chunks = _geometry_points(obj_eval.evaluated_geometry(), depsgraph, edit_mesh=edit)
    chunks = [c for c in chunks if len(c)]
    return np.concatenate(chunks) if chunks else np.zeros((0, 3))


def _geometry_count(geometry, depsgraph, depth: int = 0) -> int:
    """What ``_geometry_points`` would return, counted without reading a coordinate."""
    count = sum(len(getattr(c, attr)) for c, attr in ((geometry.mesh, "vertices"),
                                                      (geometry.pointcloud, "points")) if c)
    if depth < _MAX_DEPTH:
        for ref, transforms in _instances(geometry):
            count += len(transforms) * sum(_geometry_count(sub, depsgraph, depth + 1)
                                           for sub, _ in _reference_geometries(ref, depsgraph))
    return count


def point_count(obj, depsgraph) -> int:
    """How many points ``obj`` gives (the panel's estimate: cheap enough to draw)."""
    obj_eval = obj.evaluated_get(depsgraph)
    geometry = obj_eval.evaluated_geometry()
    if obj.type == "MESH" and obj.mode == "EDIT":
        return len(_edit_mesh_points(obj_eval)) + _geometry_count(geometry, depsgraph) - (
            len(geometry.mesh.vertices) if geometry.mesh else 0)
    return _geometry_count(geometry, depsgraph)


def _world_points(obj, depsgraph) -> np.ndarray:
    """World-space points of one source, checked for everything but their number."""
    if (problem := source_problem(obj)) is not None:
        raise SourceError(problem)
    name = obj.name
    local = local_points(obj, depsgraph)
    bad = ~np.isfinite(local).all(axis=1)
    if bad.any():
        raise SourceError(f"'{name}' has {int(bad.sum())} of {len(local)} points with NaN or "
                          f"infinite coordinates (first: index {int(np.flatnonzero(bad)[0])}); "
                          "fix or delete them first.")
    matrix = np.array(obj.evaluated_get(depsgraph).matrix_world, dtype=np.float64)
    world = local @ matrix[:3, :3].T + matrix[:3, 3]
    if not np.isfinite(world).all():
        raise SourceError(f"'{name}' has a non-finite world transform; check its scale and parents.")
    return world


def _check_count(count: int, subject: str, verb: str = "has", noun: str = "points") -> None:
    if count == 0:
        raise SourceError(f"{subject} {verb} no {noun} (after modifiers and geometry nodes); "
                          "nothing to wrap.")
    if count < MIN_POINTS:
        raise SourceError(f"{subject} {verb} only {count} point(s); Foil needs at least "
                          f"{MIN_POINTS}.")


def points_from_object(obj, depsgraph=None) -> np.ndarray:
    """(N, 3) float64 world-space points of ``obj``'s evaluated geometry; SourceError if unusable."""
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    world = _world_points(obj, depsgraph)
    _check_count(len(world), f"'{obj.name}'", noun="vertices" if obj.type == "MESH" else "points")
    return world


def points_from_objects(objects, depsgraph=None) -> np.ndarray:
    """The points of several objects as one cloud, in world space (each may have few points; all
    together need ``MIN_POINTS``)."""
    objects = list(objects)
    if len(objects) == 1:
        return points_from_object(objects[0], depsgraph)
    if depsgraph is None:
        depsgraph = bpy.context.evaluated_depsgraph_get()
    chunks = [_world_points(obj, depsgraph) for obj in objects]
    world = np.concatenate(chunks) if chunks else np.zeros((0, 3))
    names = ", ".join(f"'{o.name}'" for o in objects[:3]) + (" ..." if len(objects) > 3 else "")
    _check_count(len(world), names or "The selection", verb="have" if objects else "has")
    return world
