"""Blender's own tools as benchmark peers: what an artist uses instead of the foil.

They run in the project's Python (the one with the ``bpy`` module), not the peers' .venv-bench:
bench/run.py picks the interpreter per method (``Method.runtime`` in bench/methods.py). Each builds
the cloud as a mesh of loose vertices in an empty file, adds a modifier, evaluates it with the
depsgraph and reads the evaluated mesh's triangles with ``foreach_get``. The time is the
evaluation; building the cloud object and reading the mesh back are the conversion.

The settings are the ones an artist would choose from the cloud's mean spacing ``d``:

* Points to Volume -> Volume to Mesh: radius 2d, because area-uniform samples leave gaps of a few
  d that smaller balls do not bridge; voxel size d, half the radius, so the balls stay round enough
  to merge while the mesh stays near 25 triangles per point (d/2 gives 108 per point on the 2k
  bunny, 217,716 triangles, for a surface offset by the radius all the same); Volume to Mesh at the
  grid's own resolution, threshold 0.1 and adaptivity 0 (the node's defaults). The mesh is the
  boundary of the union of balls: a thick shell with an outer and an inner surface (two or more
  components), with a handle wherever a gap in the cloud opens a tunnel through the shell.
* Shrinkwrap: an icosphere around the cloud (centred on its bounding box, radius 1.05 times the
  farthest point), with the subdivision whose vertex count is nearest (in ratio) to the foil's 0.75
  vertices per point, shrunk with Nearest Vertex: the target is a point cloud without faces, and
  Nearest Surface Point, Project and Target Normal Project need faces to land on (on a
  vertex-only target they leave the sphere where it is; tests/bench/test_blender_peers.py).
* The SDF grid nodes (Points to SDF Grid -> Grid to Mesh, same radius and voxel size, level 0): a
  Blender 5 feature. Blender 4.5 registers the node types but keeps them behind Preferences >
  Experimental, so on Blender before 5.0 the method reports itself unavailable (``Unavailable``).
"""

from __future__ import annotations

import time

import numpy as np

from methods import MethodOutput, Unavailable

SDF_MIN_VERSION = (5, 0, 0)
FOIL_VERTICES_PER_POINT = 0.75


def _empty_scene():
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy


def _cloud_object(bpy, points):
    """The cloud as an object whose mesh has vertices only (as a PLY scan imports)."""
    mesh = bpy.data.meshes.new("cloud")
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", np.ascontiguousarray(points, np.float32).ravel())
    mesh.update()
    obj = bpy.data.objects.new("cloud", mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _evaluated_triangles(bpy, obj):
    """(seconds to evaluate, vertices, triangles) of ``obj`` with its modifiers."""
    t0 = time.perf_counter()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    mesh.calc_loop_triangles()
    core = time.perf_counter() - t0
    try:
        co = np.empty(3 * len(mesh.vertices), np.float32)
        mesh.vertices.foreach_get("co", co)
        tri = np.empty(3 * len(mesh.loop_triangles), np.int32)
        mesh.loop_triangles.foreach_get("vertices", tri)
    finally:
        evaluated.to_mesh_clear()
    return core, co.reshape(-1, 3).astype(np.float64), tri.reshape(-1, 3).astype(np.int64)


def _node_modifier(bpy, obj, build):
    """A Geometry Nodes modifier on ``obj`` (returned): ``build(tree, geometry_socket)`` returns the
    tree's output socket."""
    tree = bpy.data.node_groups.new("bench", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in = tree.nodes.new("NodeGroupInput")
    group_out = tree.nodes.new("NodeGroupOutput")
    tree.links.new(build(tree, group_in.outputs[0]), group_out.inputs[0])
    obj.modifiers.new("bench", "NODES").node_group = tree
    return obj


def _run(points, build, extra):
    """Time the evaluation of the object ``build(bpy, cloud_object)`` returns."""
    t0 = time.perf_counter()
    bpy = _empty_scene()
    obj = build(bpy, _cloud_object(bpy, points))
    convert = time.perf_counter() - t0
    core, V, F = _evaluated_triangles(bpy, obj)
    t1 = time.perf_counter()
    extra = dict(extra, blender=bpy.app.version_string)
    return MethodOutput(V, F, core, convert + time.perf_counter() - t1, extra)


def _radius_voxel(ctx):
    return 2.0 * ctx["spacing"], ctx["spacing"]


def points_to_volume(points, ctx):
    radius, voxel = _radius_voxel(ctx)

    def build(tree, geometry):
        to_volume = tree.nodes.new("GeometryNodePointsToVolume")
        to_volume.resolution_mode = "VOXEL_SIZE"
        to_volume.inputs["Radius"].default_value = radius
        to_volume.inputs["Voxel Size"].default_value = voxel
        to_mesh = tree.nodes.new("GeometryNodeVolumeToMesh")
        to_mesh.resolution_mode = "GRID"
        tree.links.new(geometry, to_volume.inputs["Points"])
        tree.links.new(to_volume.outputs["Volume"], to_mesh.inputs["Volume"])
        return to_mesh.outputs["Mesh"]

    return _run(points, lambda bpy, obj: _node_modifier(bpy, obj, build),
                {"radius": radius, "voxel_size": voxel, "threshold": 0.1})


def _sdf_unavailable(bpy) -> str | None:
    version = tuple(bpy.app.version)
    if version >= SDF_MIN_VERSION and hasattr(bpy.types, "GeometryNodePointsToSDFGrid"):
        return None
    return (f"unavailable: the SDF grid nodes are a Blender 5.0 feature; Blender "
            f"{bpy.app.version_string} has them only behind Preferences > Experimental")


def sdf_grid(points, ctx):
    import bpy

    reason = _sdf_unavailable(bpy)
    if reason:
        raise Unavailable(reason)
    radius, voxel = _radius_voxel(ctx)

    def build(tree, geometry):
        to_grid = tree.nodes.new("GeometryNodePointsToSDFGrid")
        to_grid.inputs["Radius"].default_value = radius
        to_grid.inputs["Voxel Size"].default_value = voxel
        to_mesh = tree.nodes.new("GeometryNodeGridToMesh")
        to_mesh.inputs["Threshold"].default_value = 0.0
        tree.links.new(geometry, to_grid.inputs["Points"])
        tree.links.new(to_grid.outputs[0], to_mesh.inputs["Grid"])
        return to_mesh.outputs["Mesh"]

    return _run(points, lambda bpy, obj: _node_modifier(bpy, obj, build),
                {"radius": radius, "voxel_size": voxel, "threshold": 0.0})


def icosphere_subdivisions(n_points: int) -> int:
    """The subdivision (as Blender's Add > Ico Sphere counts it: 1 is the icosahedron, s has
    10 * 4**(s - 1) + 2 vertices) nearest in ratio to the foil's vertex count for ``n_points``."""
    target = max(FOIL_VERTICES_PER_POINT * n_points, 12)
    s = np.arange(1, 10)
    return int(s[np.argmin(np.abs(np.log((10 * 4.0 ** (s - 1) + 2) / target)))])


def shrinkwrap(points, ctx, mode="NEAREST_VERTEX"):
    import bpy  # noqa: F401  (bmesh exists once bpy is loaded)
    import bmesh

    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = 1.05 * float(np.max(np.linalg.norm(points - centre, axis=1)))
    subdivisions = icosphere_subdivisions(len(points))

    def build(bpy, cloud):
        mesh = bpy.data.meshes.new("icosphere")
        bm = bmesh.new()
        bmesh.ops.create_icosphere(bm, subdivisions=subdivisions, radius=radius)
        bm.to_mesh(mesh)
        bm.free()
        sphere = bpy.data.objects.new("icosphere", mesh)
        bpy.context.scene.collection.objects.link(sphere)
        mod = sphere.modifiers.new("bench", "SHRINKWRAP")
        mod.target = cloud
        mod.wrap_method = mode
        return sphere

    # The sphere sits at the origin and the cloud is moved by -centre (to_mesh gives object space).
    out = _run(points - centre, build, {"subdivisions": subdivisions, "wrap_method": mode})
    out.vertices += centre
    return out
