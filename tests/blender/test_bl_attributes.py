"""A coloured scan gives a coloured foil: each foil vertex takes the colour (and the other point
attributes) of its nearest cloud point, as the active colour attribute the viewport shows."""

import bpy
import numpy as np

from blhelpers import mesh_object, paper_box, set_params
from foil_addon import meshio


def write_coloured_ply(path, points, colours) -> None:
    header = ["ply", "format ascii 1.0", f"element vertex {len(points)}", "property float x",
              "property float y", "property float z", "property uchar red",
              "property uchar green", "property uchar blue", "end_header"]
    rows = [f"{x} {y} {z} {r} {g} {b}" for (x, y, z), (r, g, b) in zip(points, colours)]
    path.write_text("\n".join(header + rows) + "\n")


def read_colours(mesh, name) -> np.ndarray:
    attribute = mesh.attributes[name]
    buf = np.empty(len(mesh.vertices) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", buf)
    return buf.reshape(-1, 4)


def test_a_coloured_ply_scan_gives_a_coloured_foil(empty_file, tmp_path):
    points = paper_box()
    colours = np.where(points[:, :1] > 0, [[255, 0, 0]], [[0, 0, 255]])   # +x red, -x blue
    ply = tmp_path / "scan.ply"
    write_coloured_ply(ply, points, colours)
    bpy.ops.wm.ply_import(filepath=str(ply))
    scan = bpy.context.view_layer.objects.active
    assert scan.data.color_attributes, "Blender's PLY importer keeps the colours"
    name = scan.data.color_attributes[0].name
    scan.location = (0.0, 0.0, 4.0)
    set_params(bpy.context.scene, resolution=162, subdivisions=0, max_iterations=300)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foil = bpy.data.objects[f"{scan.name}_foil"]
    mesh = foil.data
    assert mesh.color_attributes.active_color.name == name
    assert mesh.color_attributes[mesh.color_attributes.render_color_index].name == name
    x = meshio.read_positions(mesh)[:, 0]
    rgb = read_colours(mesh, name)[:, :3]
    assert np.allclose(rgb[x > 0.9], [1, 0, 0], atol=1e-3)  # nearest a +x corner or dent
    assert np.allclose(rgb[x < -0.9], [0, 0, 1], atol=1e-3)
    assert (x > 0.9).sum() > 10 and (x < -0.9).sum() > 10
    assert foil.data.materials and foil.data.materials[0].name == "Foil Colour"


def test_other_point_attributes_come_along_and_can_be_left_out(empty_file):
    src = mesh_object("Box", paper_box())
    meshio.write_attribute(src.data, "confidence", np.arange(12, dtype=np.float32))
    set_params(bpy.context.scene, resolution=42, subdivisions=0, max_iterations=100)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foil = bpy.data.objects["Box_foil"]
    values = np.empty(len(foil.data.vertices), dtype=np.float32)
    foil.data.attributes["confidence"].data.foreach_get("value", values)
    final = meshio.read_positions(foil.data).astype(np.float64)
    nearest = np.argmin(np.linalg.norm(final[:, None] - paper_box()[None], axis=2), axis=1)
    assert np.array_equal(values, nearest.astype(np.float32))
    bpy.context.scene.foil.carry_attributes = False
    bpy.context.scene.foil.replace_previous = True
    assert bpy.ops.foil.wrap(source="Box") == {"FINISHED"}
    assert "confidence" not in bpy.data.objects["Box_foil"].data.attributes
