"""Colours and other point attributes carried from the cloud to the foil: each foil vertex takes
the values of its nearest cloud point. Photogrammetry clouds are coloured (a PLY's "Col"); the
foil gets that colour as its active colour attribute, shown by a "Foil Colour" material and by
Solid shading set to Attribute (tests/blender/test_bl_attributes.py).

Only POINT-domain attributes of the source's own mesh and point cloud components are read
(instances and other components fill with white or zero), in the order ``source.local_points``
gives the points.
"""

from __future__ import annotations

import bpy
import numpy as np
from scipy.spatial import cKDTree

from . import meshio

#: Blender attribute type -> (foreach field, components, NumPy type)
_TYPES = {"FLOAT_COLOR": ("color", 4, np.float32), "BYTE_COLOR": ("color", 4, np.float32),
          "FLOAT": ("value", 1, np.float32), "INT": ("value", 1, np.int32),
          "FLOAT_VECTOR": ("vector", 3, np.float32)}
_SKIP = {"position", "radius", "id"}
MATERIAL_NAME = "Foil Colour"


def _carried(attribute) -> bool:
    return (attribute.domain == "POINT" and attribute.data_type in _TYPES
            and not attribute.name.startswith((".", "foil_")) and attribute.name not in _SKIP)


def _read(attribute, count: int) -> np.ndarray:
    field, width, dtype = _TYPES[attribute.data_type]
    buf = np.empty(count * width, dtype=dtype)
    attribute.data.foreach_get(field, buf)
    return buf.reshape(count, width)


def _fill(data_type: str, count: int) -> np.ndarray:
    _field, width, dtype = _TYPES[data_type]
    return np.full((count, width), 1 if data_type.endswith("COLOR") else 0, dtype=dtype)


def _components(obj, depsgraph):
    """(geometry set, [(component or None, point count)]) of the points ``source.local_points``
    reads, in order; the set is returned to keep its components alive (None in Edit Mode)."""
    from . import source
    if obj.type == "MESH" and obj.mode == "EDIT":
        return None, None  # the edit mesh: read through to_mesh by the caller
    total = source.point_count(obj, depsgraph)  # first: a later evaluated_geometry() frees this one's
    geometry = obj.evaluated_get(depsgraph).evaluated_geometry()
    parts = [(c, len(getattr(c, attr))) for c, attr in ((geometry.mesh, "vertices"),
                                                       (geometry.pointcloud, "points")) if c]
    rest = total - sum(n for _c, n in parts)
    return geometry, parts + ([(None, rest)] if rest else [])


def point_attributes(obj, depsgraph) -> dict[str, tuple[str, np.ndarray]]:
    """{name: (data type, (N, k) values)} of ``obj``'s carried point attributes."""
    _geometry, parts = _components(obj, depsgraph)
    if parts is None:
        obj_eval = obj.evaluated_get(depsgraph)
        mesh = obj_eval.to_mesh()
        try:
            return {a.name: (a.data_type, _read(a, len(mesh.vertices)))
                    for a in mesh.attributes if _carried(a)}
        finally:
            obj_eval.to_mesh_clear()
    types = {}
    for data, _n in parts:
        for a in (data.attributes if data is not None else ()):
            if _carried(a):
                types.setdefault(a.name, a.data_type)
    out = {}
    for name, data_type in types.items():
        chunks = []
        for data, n in parts:
            a = data.attributes.get(name) if data is not None else None
            same = a is not None and a.data_type == data_type and a.domain == "POINT"
            chunks.append(_read(a, n) if same else _fill(data_type, n))
        out[name] = (data_type, np.concatenate(chunks))
    return out


def carry(foil, sources, cloud_points: np.ndarray, foil_world: np.ndarray, depsgraph) -> list[str]:
    """Give ``foil`` the carried attributes of ``sources`` (whose world points, in order, are
    ``cloud_points``) from each vertex's nearest point; returns the names written."""
    per_source = [point_attributes(obj, depsgraph) for obj in sources]
    from . import source
    counts = [source.point_count(obj, depsgraph) for obj in sources]
    if sum(counts) != len(cloud_points) or not any(per_source):
        return []
    nearest = cKDTree(cloud_points).query(foil_world, k=1)[1]
    names = {n: t for attrs in per_source for n, (t, _v) in attrs.items()}
    written = []
    for name, data_type in names.items():
        values = np.concatenate([attrs[name][1] if name in attrs and attrs[name][0] == data_type
                                 else _fill(data_type, n) for attrs, n in zip(per_source, counts)])
        meshio.write_attribute(foil.data, name, values[nearest], kind=data_type)
        written.append(name)
    colours = [n for n in written if names[n].endswith("COLOR")]
    if colours:
        _show_colour(foil, colours[0])
    return written


def _show_colour(foil, name: str) -> None:
    """Make ``name`` the colour the viewport and renders show."""
    attributes = foil.data.color_attributes
    index = attributes.find(name)
    attributes.active_color_index = index
    attributes.render_color_index = index
    material = bpy.data.materials.get(MATERIAL_NAME)
    if material is None:
        material = bpy.data.materials.new(MATERIAL_NAME)
        material.use_nodes = True
        nodes = material.node_tree.nodes
        shader = nodes.get("Principled BSDF")
        colour = nodes.new("ShaderNodeVertexColor")  # the Color Attribute node; empty = active
        material.node_tree.links.new(colour.outputs["Color"], shader.inputs["Base Color"])
    foil.data.materials.append(material)
