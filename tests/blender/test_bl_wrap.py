"""bpy.ops.foil.wrap() headless (the execute path) on the paper's box and on a bunny cloud."""

import bpy
import numpy as np
import pytest

from blhelpers import SMALL, edge_face_counts, mesh_object, paper_box, set_params
from foil_addon import api, meshio
from foil_addon.source import points_from_object


def vertex_co(obj) -> np.ndarray:
    return meshio.read_positions(obj.data).copy()


def check_foil(foil, source_name):
    mesh = foil.data
    counts = edge_face_counts(mesh)
    assert (counts == 2).all(), "every edge of a closed manifold foil is in exactly two faces"
    assert len(mesh.vertices) - len(mesh.edges) + len(mesh.polygons) == 2  # a sphere
    assert foil["foil_source"] == source_name
    key = mesh.shape_keys
    assert key is not None and key.use_relative is False
    scene = bpy.context.scene
    fcurve = meshio._fcurves_of(key.animation_data).find("eval_time")
    points = fcurve.keyframe_points
    assert len(points) == len(key.key_blocks) - 1 >= 2  # the Basis is the final foil itself
    assert points[0].co[0] == scene.frame_start and points[-1].co[0] == scene.frame_end
    assert points[0].co[1] == pytest.approx(10.0)
    assert points[-1].co[1] == pytest.approx(10.0 * (len(key.key_blocks) - 1))
    assert key.key_blocks[1].name == "iteration_00000"
    assert "foil_fixed" in foil.vertex_groups
    return key


def test_paper_box(empty_file):
    src = mesh_object("Box", paper_box(2.0))
    src.location = (1.0, -2.0, 0.5)
    before = vertex_co(src)
    set_params(bpy.context.scene, **SMALL)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foil = bpy.data.objects["Box_foil"]
    key = check_foil(foil, "Box")
    assert np.array_equal(vertex_co(src), before), "the source is never modified"
    assert src.data.shape_keys is None and len(src.modifiers) == 0
    # every box point ends on (or just outside) the foil; the 8 corners are held
    final = meshio.read_positions(foil.data).astype(np.float64)
    world = points_from_object(src, bpy.context.evaluated_depsgraph_get())
    nearest = np.min(np.linalg.norm(world[:, None] - final[None], axis=2), axis=1)
    assert nearest.max() < 0.25
    assert sum(1 for v in foil.data.vertices if v.groups) >= 8
    last = key.key_blocks[-1]
    co = np.empty(len(last.data) * 3, dtype=np.float32)
    last.points.foreach_get("co", co)
    assert np.array_equal(co.reshape(-1, 3), final)
    assert "Box" in bpy.context.scene.foil.last_summary


def test_rewrap_keeps_or_replaces_previous(empty_file):
    mesh_object("Box", paper_box())
    settings = bpy.context.scene.foil
    set_params(bpy.context.scene, resolution=42, subdivisions=0, max_iterations=60)
    bpy.ops.foil.wrap()
    # the foil is now active: a second click wraps its source again, not the foil
    assert bpy.context.view_layer.objects.active.name == "Box_foil"
    bpy.ops.foil.wrap()
    assert len(api.foils_of("Box")) == 2
    settings.replace_previous = True
    bpy.ops.foil.wrap(source="Box")
    assert len(api.foils_of("Box")) == 1
    assert not [m for m in bpy.data.meshes if m.users == 0], "replaced foils leave no orphan meshes"


def bunny_cloud(path, n=1500, seed=0) -> np.ndarray:
    """Area-uniform samples on the OBJ's triangles."""
    V, F = [], []
    for line in open(path):
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(w.split("/")[0]) - 1 for w in line.split()[1:]]
            F += [[idx[0], idx[i], idx[i + 1]] for i in range(1, len(idx) - 1)]
    V, F = np.array(V), np.array(F)
    tri = V[F]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(F), n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[pick]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])


def test_bunny(empty_file, shared_models):
    cloud = bunny_cloud(shared_models / "stanford-bunny.obj")
    src = mesh_object("Bunny", cloud * 10.0)
    src.rotation_euler = (1.5707963, 0.0, 0.0)  # the OBJ is y-up
    before = vertex_co(src)
    set_params(bpy.context.scene, resolution=162, subdivisions=1, max_iterations=500)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    key = check_foil(bpy.data.objects["Bunny_foil"], "Bunny")
    assert len(key.key_blocks) >= 10
    flips = bpy.data.objects["Bunny_foil"]["foil_edge_flips"]
    assert isinstance(flips, int) and flips >= 0
    assert np.array_equal(vertex_co(src), before)


def test_saved_file_headless(empty_file, tmp_path):
    """``blender -b file.blend --python-expr "import bpy; bpy.ops.foil.wrap()"``: the settings
    saved in the file are used and the active object is wrapped."""
    mesh_object("Box", paper_box())
    set_params(bpy.context.scene, resolution=42, subdivisions=0, max_iterations=200, pressure=1.5)
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert bpy.context.scene.foil.pressure == 1.5
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foil = bpy.data.objects["Box_foil"]
    assert '"pressure": 1.5' in foil["foil_params"] and len(foil.data.vertices) == 42
