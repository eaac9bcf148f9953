"""create_foil_object on a synthetic result: mesh, shape keys, eval_time animation, diagnostics."""

import bpy
import numpy as np
import pytest

from blhelpers import edge_face_counts
from foil_addon import api, meshio
from foil_addon.core import WrapResult
from foil_testkit.testshapes import icosphere


def synthetic_result(k=12, subdivisions=2, repeat_at=None):
    V, F = icosphere(subdivisions)
    scale = np.linspace(2.0, 1.0, k)
    frames = (scale[:, None, None] * V[None]).astype(np.float32)
    iterations = np.arange(k) * 5
    if repeat_at is not None:  # two frames at one iteration, as around a subdivision
        iterations[repeat_at + 1:] -= 5
    fixed = np.zeros(len(V), dtype=bool)
    fixed[:7] = True
    stats = {"iteration": iterations, "level": np.zeros(k, dtype=int)}
    return WrapResult(vertices=frames[-1].astype(np.float64), faces=F, frames=frames, fixed=fixed,
                      stats=stats, converged=True, iterations=int(iterations[-1]), message="ok",
                      snapped_point=np.where(fixed, np.arange(len(V)), -1))


def evaluated_positions(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(depsgraph).to_mesh()
    try:
        return meshio.read_positions(mesh)
    finally:
        obj.evaluated_get(depsgraph).to_mesh_clear()


def test_foil_object_layout(empty_file):
    result = synthetic_result()
    scene = bpy.context.scene
    scene.frame_start = 10
    cloud = bpy.data.objects.new("Cloud", None)
    obj = api.create_foil_object(bpy.context, result, "Cloud_foil", frames_per_iteration=0.5,
                                 source_name="Cloud", fit_frame_range=True)
    mesh = obj.data
    assert obj.name == "Cloud_foil" and obj["foil_source"] == cloud
    assert len(mesh.vertices) == len(result.vertices) and len(mesh.polygons) == len(result.faces)
    assert (edge_face_counts(mesh) == 2).all()
    assert np.array_equal(meshio.read_faces(mesh), result.faces)

    key = mesh.shape_keys
    assert key.use_relative is False
    blocks = key.key_blocks
    assert len(blocks) == 1 + len(result.frames)  # Basis (= the final foil) + one per frame
    assert blocks[0].name == "Basis" and blocks[1].name == "iteration_00000"
    assert blocks[2].name == "iteration_00005"
    assert np.array_equal(meshio.read_positions(mesh), result.frames[-1])
    for i, block in enumerate(blocks):
        co = np.empty(len(block.data) * 3, dtype=np.float32)
        block.points.foreach_get("co", co)
        expected = result.frames[-1] if i == 0 else result.frames[i - 1]
        assert np.array_equal(co.reshape(-1, 3), expected)
        assert block.value == 0.0
        assert block.frame == pytest.approx(10.0 * i)

    fcurves = meshio._fcurves_of(key.animation_data)
    assert len(fcurves) == 1 and fcurves[0].data_path == "eval_time"
    points = fcurves[0].keyframe_points
    assert len(points) == len(result.frames)
    assert all(p.interpolation == "LINEAR" for p in points)
    assert points[0].co[0] == 10 and points[-1].co[0] == scene.frame_end
    assert scene.frame_start == 10 and scene.frame_end == 10 + round(55 * 0.5)
    assert [p.co[1] for p in points] == pytest.approx([10.0 * i for i in range(1, len(blocks))])

    for frame, index in ((scene.frame_start, 0), (scene.frame_end, -1)):
        scene.frame_set(frame)
        assert np.allclose(evaluated_positions(obj), result.frames[index], atol=1e-5)

    group = obj.vertex_groups["foil_fixed"]
    members = [v.index for v in mesh.vertices if any(g.group == group.index for g in v.groups)]
    assert members == list(range(7))
    for name in ("foil_displacement", "foil_travel", "foil_snapped_point"):
        assert name in mesh.attributes
    assert obj.select_get() and bpy.context.view_layer.objects.active == obj


def test_stride_and_repeated_iterations(empty_file):
    result = synthetic_result(k=12, repeat_at=4)  # frames 4 and 5 share iteration 20
    obj = api.create_foil_object(bpy.context, result, "f", stride=3)
    iterations = result.stats["iteration"]
    chosen = api.playback_indices(iterations, 3)
    assert chosen[0] == 0 and chosen[-1] == len(iterations) - 1
    assert 4 not in chosen  # the first of the two frames at iteration 20 is dropped
    assert len(obj.data.shape_keys.key_blocks) == 1 + len(chosen)
    times = [p.co[0] for p in meshio._fcurves_of(obj.data.shape_keys.animation_data)[0].keyframe_points]
    assert all(b > a for a, b in zip(times, times[1:]))


def test_collection_target_and_no_animation(empty_file):
    coll = bpy.data.collections.new("Foils")
    bpy.context.scene.collection.children.link(coll)
    obj = api.create_foil_object(coll, synthetic_result(), "still", animate=False)
    assert obj.name in coll.objects and obj.data.shape_keys is None
    assert np.allclose(meshio.read_positions(obj.data), synthetic_result().vertices, atol=1e-6)


def test_failure_leaves_nothing_behind(empty_file):
    bad = synthetic_result()
    bad.faces = bad.faces + 10_000
    with pytest.raises(ValueError):
        api.create_foil_object(bpy.context, bad, "broken")
    assert "broken" not in bpy.data.objects and "broken" not in bpy.data.meshes
