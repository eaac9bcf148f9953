"""Test clouds: the paper's box, analytic shapes with true surfaces, mesh sampling, spacing."""

import numpy as np
import pytest

from foil_testkit import clouds
from foil_addon.core.geometry.quality import (edge_topology, point_mesh_distance, self_intersections,
                                     triangle_min_angles)
from foil_testkit.testshapes import signed_volume

SHAPES = [(clouds.sphere, 0, 1e-3), (clouds.l_prism, 0, 1e-12), (clouds.star_prism, 0, 1e-12),
          (clouds.torus, 1, 1e-3)]


def test_paper_box_layout_and_scale():
    c = clouds.paper_box(2.0)
    P = c.points
    assert P.shape == (12, 3) and np.asarray(c).shape == (12, 3) and len(c) == 12
    corners = np.array([[x, y, z] for x in (-2, 2) for y in (-2, 2) for z in (-2, 2)])
    assert {tuple(p) for p in corners} == {tuple(p) for p in P[:8]}
    side = P[8:]
    assert np.allclose(np.linalg.norm(side, axis=1), 0.85 * 2.0) and np.all(side[:, 2] == 0)
    assert np.allclose(np.abs(side).max(axis=1), 1.7)  # one on each of +-x, +-y
    assert sorted(map(tuple, np.sign(side).astype(int))) == sorted(
        [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)])
    t = edge_topology(c.true_faces)
    assert t.valid_closed_manifold and t.genus == 0
    # Dented by 4 pyramids of base 4^2 and height 0.3: V = 64 - 4 * 16 * 0.3 / 3.
    assert signed_volume(c.true_vertices, c.true_faces) == pytest.approx(64 - 6.4)
    assert point_mesh_distance(c.true_vertices, c.true_faces, P).max() < 1e-12


def test_paper_four_points_are_the_coplanar_dents():
    four = clouds.paper_four_points().points
    box = clouds.paper_box().points
    assert four.shape == (4, 3) and np.array_equal(four, box[8:])
    assert np.linalg.matrix_rank(four[1:] - four[0]) == 2


@pytest.mark.parametrize("make,genus,on_surface", SHAPES)
def test_shape_clouds(make, genus, on_surface):
    c = make(1500, seed=3)
    assert c.points.shape == (1500, 3) and c.points.dtype == np.float64
    assert np.array_equal(c.points, make(1500, seed=3).points)
    assert not np.array_equal(c.points, make(1500, seed=4).points)
    t = edge_topology(c.true_faces)
    assert t.valid_closed_manifold and t.genus == genus
    assert signed_volume(c.true_vertices, c.true_faces) > 0
    assert len(self_intersections(c.true_vertices, c.true_faces)) == 0
    assert triangle_min_angles(c.true_vertices, c.true_faces).min() > 1.0
    d = point_mesh_distance(c.true_vertices, c.true_faces, c.points)
    assert d.max() < on_surface


def test_l_prism_is_area_uniform():
    c = clouds.l_prism(20000, seed=1)
    on_caps = np.isclose(np.abs(c.points[:, 2]), 0.5)
    # Caps: 2 x area 3; walls: perimeter 8 x height 1.
    p = 6 / 14
    assert abs(on_caps.mean() - p) < 5 * np.sqrt(p * (1 - p) / len(on_caps))


def test_torus_is_area_uniform():
    c = clouds.torus(20000, seed=2)
    outer = np.hypot(c.points[:, 0], c.points[:, 1]) > 1.0  # cos v > 0
    R, r = 1.0, 0.35
    p = (np.pi * R + 2 * r) / (2 * np.pi * R)  # share of area where cos v > 0
    assert abs(outer.mean() - p) < 5 * np.sqrt(p * (1 - p) / len(outer))


def test_sphere_is_uniform_in_direction():
    P = clouds.sphere(20000, seed=5).points
    assert np.allclose(np.linalg.norm(P, axis=1), 1.0)
    assert np.all(np.abs(P.mean(axis=0)) < 5 / np.sqrt(3 * len(P)))
    assert abs(np.mean(P[:, 2] > 0.5) - 0.25) < 0.02  # a cap's share is its height / 2


def test_from_mesh_with_noise():
    box = clouds.paper_box()
    clean = clouds.from_mesh(box.true_vertices, box.true_faces, 4000, seed=0)
    assert point_mesh_distance(box.true_vertices, box.true_faces, clean.points).max() < 1e-12
    noisy = clouds.from_mesh(box.true_vertices, box.true_faces, 4000, seed=0, noise=0.002)
    sigma = 0.002 * np.sqrt(12.0)  # diagonal of the 2 x 2 x 2 box
    d = point_mesh_distance(box.true_vertices, box.true_faces, noisy.points)
    assert 0.7 * sigma * np.sqrt(2 / np.pi) < d.mean() < 1.3 * sigma * np.sqrt(2 / np.pi)


def test_mean_spacing_of_a_grid_ignores_duplicates():
    g = np.stack(np.meshgrid(*[np.arange(6) * 0.25] * 3), -1).reshape(-1, 3)
    assert clouds.mean_spacing(g) == pytest.approx(0.25)
    assert clouds.mean_spacing(np.vstack([g, g[:50]])) == pytest.approx(0.25)
    assert clouds.mean_spacing(np.ones((5, 3))) == 0.0


def test_merge_coincident_welds_and_drops_collapsed_faces():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]], dtype=float)
    U, F = clouds.merge_coincident(V, [[0, 1, 2], [0, 3, 2], [1, 3, 2]])
    assert len(U) == 3 and len(F) == 2 and np.array_equal(U[F[0]], U[F[1]])


def test_load_model_or_skip():
    if not clouds.model_path("spot").is_file():
        with pytest.raises(FileNotFoundError, match="not found"):
            clouds.load_model("spot")
        pytest.skip(f"{clouds.models_dir()} absent: the shared test models are not here")
    c = clouds.load_model("spot", n=3000, seed=1, noise=0.0)
    assert c.points.shape == (3000, 3) and c.name == "spot"
    t = edge_topology(c.true_faces)
    assert t.valid_closed_manifold and t.genus == 0
    assert point_mesh_distance(c.true_vertices, c.true_faces, c.points).max() < 1e-9
    with pytest.raises(FileNotFoundError):
        clouds.load_model("no-such-model")


def test_the_models_folder_is_the_shared_folder_beside_the_repository(monkeypatch):
    """Model-based tests skip when the folder is absent, so a wrong default would hide them all."""
    from pathlib import Path
    monkeypatch.delenv("FOIL_MODELS_DIR", raising=False)
    root = Path(__file__).resolve().parents[2]
    assert clouds.models_dir() == root.parent / "shared" / "models"
