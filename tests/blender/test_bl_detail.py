"""Detail Size (scene units) sets the foil's resolution: its edges come out near that length."""

import bpy
import numpy as np
import pytest

from blhelpers import edge_face_counts, mesh_object, paper_box, set_params
from foil_addon import detail, meshio, props


def mean_edge(obj) -> float:
    faces = meshio.read_faces(obj.data)
    x = meshio.read_positions(obj.data).astype(np.float64) @ np.array(obj.matrix_world)[:3, :3].T
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]],
                                              faces[:, [2, 0]]]), axis=1), axis=0)
    return float(np.linalg.norm(x[edges[:, 0]] - x[edges[:, 1]], axis=1).mean())


def test_the_inscribed_ellipsoid_area():
    assert detail.ellipsoid_area([2, 2, 2]) == pytest.approx(4 * np.pi, rel=0.011)
    assert detail.ellipsoid_area([4, 2, 2]) > detail.ellipsoid_area([2, 2, 2])


@pytest.mark.parametrize("size", [0.6, 0.35])
def test_detail_size_gives_edges_of_about_that_length(empty_file, size):
    src = mesh_object("Box", paper_box())
    src.scale = (2.0, 2.0, 2.0)  # world units count, not the mesh's own
    scene = bpy.context.scene
    set_params(scene, max_iterations=400)
    scene.foil.detail_size_auto, scene.foil.detail_size = False, size
    params = props.params_from_settings(scene.foil, src)
    assert params.subdivisions is None and params.target_vertices > 12
    assert bpy.ops.foil.wrap() == {"FINISHED"}
    foil = bpy.data.objects["Box_foil"]
    assert (edge_face_counts(foil.data) == 2).all()
    assert 0.8 * size < mean_edge(foil) < 1.5 * size


def test_auto_detail_leaves_the_core_to_decide(empty_file):
    src = mesh_object("Box", paper_box())
    settings = bpy.context.scene.foil
    assert settings.detail_size_auto
    assert props.params_from_settings(settings, src).target_vertices is None
