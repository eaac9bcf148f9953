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
    assert foil["foil_source"] == bpy.data.objects[source_name]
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
    src.rotation_euler = (0.4, 0.0, 1.0)
    src.scale = (1.0, 2.0, 1.0)
    before = vertex_co(src)
    set_params(bpy.context.scene, **SMALL)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foil = bpy.data.objects["Box_foil"]
    key = check_foil(foil, "Box")
    assert np.array_equal(vertex_co(src), before), "the source is never modified"
    assert src.data.shape_keys is None and len(src.modifiers) == 0
    # the foil is in its source's frame: same transform, local-space vertices; every box point
    # ends on (or just outside) the foil; the 8 corners are held
    assert np.allclose(np.array(foil.matrix_world), np.array(src.matrix_world))
    final = meshio.read_positions(foil.data).astype(np.float64)
    local = paper_box(2.0)
    nearest = np.min(np.linalg.norm(local[:, None] - final[None], axis=2), axis=1)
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


def test_renaming_the_source_keeps_rewrap_and_replace_previous(empty_file):
    src = mesh_object("Scan", paper_box())
    settings = bpy.context.scene.foil
    set_params(bpy.context.scene, resolution=42, subdivisions=0, max_iterations=60)
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    first = bpy.context.view_layer.objects.active
    src.name = "Scan (cleaned)"
    assert api.source_of(first) == src and api.foils_of(src) == [first]
    settings.replace_previous = True
    assert bpy.ops.foil.wrap() == {"FINISHED"}  # the active foil stands for its renamed source
    foils = api.foils_of(src)
    assert len(foils) == 1 and foils[0].name.startswith("Scan (cleaned)_foil")
    assert "Scan_foil" not in bpy.data.objects, "the foil made before the rename was replaced"


@pytest.mark.parametrize("timing, fit, expect_range, expect_keys", [
    ("SCENE", False, (5, 80), (5, 80)),       # the default: the user's range, filled
    ("LENGTH", False, (5, 80), (5, 45)),      # 40 frames from the start, range kept
    ("LENGTH", True, (5, 45), (5, 45)),       # asked for: the range fits the animation
])
def test_the_timeline_is_kept_unless_asked(empty_file, timing, fit, expect_range, expect_keys):
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 5, 80
    scene.frame_set(30)
    mesh_object("Box", paper_box())
    set_params(scene, resolution=42, subdivisions=0, max_iterations=60)
    settings = scene.foil
    settings.animation_timing, settings.animation_length, settings.fit_frame_range = timing, 40, fit
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end) == expect_range
    assert scene.frame_current == (expect_keys[1] if fit else 30)
    key = bpy.data.objects["Box_foil"].data.shape_keys
    points = meshio._fcurves_of(key.animation_data).find("eval_time").keyframe_points
    assert (points[0].co[0], points[-1].co[0]) == expect_keys


def test_selected_objects_wrapped_as_one_cloud(empty_file):
    from foil_addon import panel
    left = mesh_object("Left", paper_box())
    right = mesh_object("Right", paper_box())
    right.location = (2.6, 0.0, 0.0)
    bpy.context.view_layer.update()
    for obj in (left, right):
        obj.select_set(True)
    bpy.context.view_layer.objects.active = left
    settings = bpy.context.scene.foil
    settings.combine_selected = True
    set_params(bpy.context.scene, resolution=162, subdivisions=1, max_iterations=800)
    assert panel._estimate(bpy.context, settings).startswith("Estimate: 24 points")
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foils = [o for o in bpy.data.objects if "foil_iterations" in o]
    assert len(foils) == 1 and api.source_of(foils[0]) == left
    foil = foils[0]
    assert (edge_face_counts(foil.data) == 2).all()
    m = np.array(foil.matrix_world)
    final = meshio.read_positions(foil.data).astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    assert final[:, 0].max() > 3.0 and final[:, 0].min() < -0.5, "one foil spans both boxes"
    cloud = np.vstack([paper_box(), paper_box() + [2.6, 0, 0]])
    nearest = np.min(np.linalg.norm(cloud[:, None] - final[None], axis=2), axis=1)
    assert nearest.max() < 0.3
