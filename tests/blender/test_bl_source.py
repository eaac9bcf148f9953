"""Points come from the evaluated geometry (modifiers, geometry nodes) in world space."""

import bpy
import numpy as np
import pytest
from mathutils import Matrix

from blhelpers import mesh_object, paper_box
from foil_addon import meshio
from foil_addon.source import points_from_object


def depsgraph():
    return bpy.context.evaluated_depsgraph_get()


def test_world_transform_applied(empty_file):
    obj = mesh_object("Box", paper_box())
    obj.location = (3.0, 0.0, -1.0)
    obj.rotation_euler = (0.3, 0.2, 0.1)
    obj.scale = (2.0, 1.0, 0.5)
    bpy.context.view_layer.update()
    pts = points_from_object(obj, depsgraph())
    m = np.array(obj.matrix_world)
    expected = paper_box() @ m[:3, :3].T + m[:3, 3]
    assert pts.dtype == np.float64 and pts.shape == (12, 3)
    assert np.allclose(pts, expected, atol=1e-6)


def test_modifiers_are_applied_and_source_untouched(empty_file):
    obj = mesh_object("Box", paper_box())
    mod = obj.modifiers.new("Array", "ARRAY")
    mod.count = 3
    before = meshio.read_positions(obj.data).copy()
    pts = points_from_object(obj, depsgraph())
    assert len(pts) == 36
    assert np.array_equal(meshio.read_positions(obj.data), before)
    assert len(obj.data.vertices) == 12


def _points_node_group(target):
    """Geometry nodes: Object Info(target) -> Mesh to Points -> output."""
    group = bpy.data.node_groups.new("ToPoints", "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group.nodes.new("NodeGroupInput")
    out = group.nodes.new("NodeGroupOutput")
    info = group.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = target
    to_points = group.nodes.new("GeometryNodeMeshToPoints")
    group.links.new(info.outputs["Geometry"], to_points.inputs["Mesh"])
    group.links.new(to_points.outputs["Points"], out.inputs[0])
    return group


def test_point_cloud_object(empty_file):
    box = mesh_object("BoxMesh", paper_box())
    cloud = bpy.data.objects.new("Cloud", bpy.data.pointclouds.new("Cloud"))
    bpy.context.scene.collection.objects.link(cloud)
    cloud.modifiers.new("Points", "NODES").node_group = _points_node_group(box)
    cloud.location = (0.0, 0.0, 5.0)
    bpy.context.view_layer.update()
    assert cloud.type == "POINTCLOUD"
    pts = points_from_object(cloud, depsgraph())
    assert pts.shape == (12, 3)
    from foil_addon.source import point_count
    assert point_count(cloud, depsgraph()) == 12  # what the panel's estimate counts
    assert np.allclose(np.sort(pts, axis=0), np.sort(paper_box() + [0, 0, 5], axis=0), atol=1e-6)


def test_geometry_nodes_points_on_a_mesh_object(empty_file):
    box = mesh_object("BoxMesh", paper_box())
    carrier = mesh_object("Carrier", np.zeros((0, 3)))
    carrier.modifiers.new("Points", "NODES").node_group = _points_node_group(box)
    pts = points_from_object(carrier, depsgraph())
    assert pts.shape == (12, 3)
    from foil_addon.source import point_count
    assert point_count(carrier, depsgraph()) == 12  # the mesh has none: its points component


def test_wrap_a_point_cloud_object(empty_file):
    box = mesh_object("BoxMesh", paper_box())
    cloud = bpy.data.objects.new("Cloud", bpy.data.pointclouds.new("Cloud"))
    bpy.context.scene.collection.objects.link(cloud)
    cloud.modifiers.new("Points", "NODES").node_group = _points_node_group(box)
    from blhelpers import set_params
    set_params(bpy.context.scene, resolution=42, subdivisions=0, max_iterations=100)
    assert bpy.ops.foil.wrap(source="Cloud") == {"FINISHED"}
    assert bpy.data.objects["Cloud_foil"]["foil_source"] == cloud


def _instance_group():
    """Geometry nodes: an icosphere (12 vertices) instanced on every input point, not realized."""
    group = bpy.data.node_groups.new("Instances", "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    inp, out = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
    ico = group.nodes.new("GeometryNodeMeshIcoSphere")
    place = group.nodes.new("GeometryNodeInstanceOnPoints")
    group.links.new(inp.outputs[0], place.inputs["Points"])
    group.links.new(ico.outputs["Mesh"], place.inputs["Instance"])
    group.links.new(place.outputs[0], out.inputs[0])
    return group


def test_unrealized_instances_are_wrapped_where_they_are_drawn(empty_file):
    from foil_addon.source import point_count
    carrier = mesh_object("Carrier", [[0, 0, 0], [5, 0, 0]])
    carrier.modifiers.new("Instances", "NODES").node_group = _instance_group()
    carrier.location = (0.0, 0.0, 3.0)
    bpy.context.view_layer.update()
    pts = points_from_object(carrier, depsgraph())
    assert pts.shape == (24, 3) and point_count(carrier, depsgraph()) == 24
    assert np.allclose(np.linalg.norm(pts[:12] - [0, 0, 3], axis=1), 1.0, atol=1e-5)
    assert np.allclose(np.linalg.norm(pts[12:] - [5, 0, 3], axis=1), 1.0, atol=1e-5)


def test_edit_mode_wraps_the_edit_mesh_as_shown(empty_file):
    import bmesh
    obj = mesh_object("Scan", np.vstack([paper_box(), [[9.0, 9.0, 9.0]]]))  # one outlier
    bpy.ops.object.mode_set(mode="EDIT")
    edit = bmesh.from_edit_mesh(obj.data)
    edit.verts.ensure_lookup_table()
    edit.verts.remove(edit.verts[12])
    bmesh.update_edit_mesh(obj.data)
    from foil_addon.source import point_count
    assert point_count(obj, depsgraph()) == 12
    pts = points_from_object(obj, depsgraph())
    assert pts.shape == (12, 3) and pts.max() < 2.0
    from blhelpers import set_params
    set_params(bpy.context.scene, resolution=42, subdivisions=0, max_iterations=60)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    assert obj.mode == "EDIT" and len(obj.data.vertices) == 13, "the source is not written to"
    assert bpy.context.view_layer.objects.active == obj, "Edit Mode is not left on another object"
    assert "Scan_foil" in bpy.data.objects
