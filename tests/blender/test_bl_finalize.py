"""Exporters get the final foil: at any frame but the last an animated foil exports its
half-contracted shape; Apply Final Shape (or Result: Final Mesh + Animated Copy) fixes that."""

import bpy
import numpy as np
import pytest

from blhelpers import mesh_object, paper_box, set_params
from foil_addon import meshio, panel


def exported_vertices(path) -> np.ndarray:
    """Every vertex the OBJ exporter writes for the whole scene, but the source box's."""
    bpy.ops.wm.obj_export(filepath=str(path), export_selected_objects=False,
                          export_materials=False, apply_modifiers=True)
    rows, name = [], None
    for line in open(path):
        if line.startswith("o "):
            name = line.split(maxsplit=1)[1].strip()
        elif line.startswith("v ") and name != "Box":
            rows.append(line.split()[1:4])
    return np.array(rows, dtype=np.float64)


def wrapped_box(result="ANIMATION"):
    mesh_object("Box", paper_box())
    scene = bpy.context.scene
    set_params(scene, resolution=42, subdivisions=0, max_iterations=60)
    scene.foil.result = result
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    scene.frame_set(scene.frame_start)       # the playhead where the user left it
    return bpy.data.objects["Box_foil"]


def final_world(foil) -> np.ndarray:
    """The final foil in world space, Y up as the OBJ exporter writes it."""
    local = meshio.read_positions(foil.data).astype(np.float64)
    m = np.array(foil.matrix_world)
    world = local @ m[:3, :3].T + m[:3, 3]
    return world[:, [0, 2, 1]] * [1, 1, -1]


def test_an_animated_foil_exports_its_current_frame_until_the_final_shape_is_applied(
        empty_file, tmp_path):
    foil = wrapped_box()
    final = final_world(foil)
    before = exported_vertices(tmp_path / "before.obj")
    assert not np.allclose(before, final, atol=1e-4), "frame 1 is the sphere, not the foil"
    note = " ".join(t for k, t in _panel_labels() if k == "label")
    assert "Apply Final Shape" in note
    assert bpy.ops.foil.apply_final_shape() == {"FINISHED"}
    assert foil.data.shape_keys is None
    assert not [a for a in bpy.data.actions if a.users == 0]
    assert np.allclose(exported_vertices(tmp_path / "after.obj"), final, atol=1e-4)


def test_final_mesh_with_an_animated_copy_that_exporters_do_not_see(empty_file, tmp_path):
    foil = wrapped_box("BOTH")
    assert foil.data.shape_keys is None
    copy = bpy.data.objects["Box_foil Animation"]
    assert copy.data.shape_keys is not None and copy.data.shape_keys.animation_data.action
    assert copy.name not in bpy.context.view_layer.objects
    exported = exported_vertices(tmp_path / "both.obj")
    assert len(exported) == len(foil.data.vertices)
    assert np.allclose(exported, final_world(foil), atol=1e-4)


def test_final_mesh_only(empty_file):
    foil = wrapped_box("FINAL")
    assert foil.data.shape_keys is None and "Box_foil Animation" not in bpy.data.objects


def _panel_labels():
    from test_bl_panel import Layout
    log = []
    panel.FOIL_PT_main.draw(type("Self", (), {"layout": Layout(log)})(), bpy.context)
    return log
