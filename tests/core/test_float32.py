"""The foil as Blender holds it: float32 rounding can make a valid float64 mesh cross itself, the
check sees it (final mesh and frames), and the crossing guard keeps sheets a float32-safe gap apart."""

import numpy as np
import pytest

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry import float32
from foil_addon.core.geometry.clearance import pair_gaps, triangle_distances
from foil_addon.core.geometry.intersect import self_intersections
from foil_addon.core.geometry.mesh import Topology, edge_lengths, vertex_faces
from foil_addon.core.guards.crossings import crossing_guard
from foil_testkit import clouds
from tests.core.test_crossings import _two_sheets

TENT_F = np.array([[0, 1, 2], [3, 4, 5]])


def _tent(apex_z):
    """Face 0 in z = 1 near (1, 1, 1); face 1's lowest corner at ``apex_z`` over its middle."""
    return np.array([[1, 1, 1], [1.5, 1, 1], [1, 1.5, 1],
                     [1.1, 1.1, apex_z], [3, 3, 2], [0, 3, 2]], dtype=np.float64)


def test_float32_step_and_clearance():
    assert float32.float32_step(1.0) == 2.0 ** -23
    assert float32.float32_step(1.99) == 2.0 ** -23
    assert float32.float32_step(1000.0) == 2.0 ** -14          # 512 <= 1000 < 1024
    # The step bounds the rounding: every float32 near 1000 is a multiple of it.
    values = np.float32(1000.0) + np.arange(5, dtype=np.float32) * np.float32(2.0 ** -14)
    assert len(np.unique(values)) == 5
    # A box of diagonal 2 around the origin reaches 2 (a diagonal from its centre): 4 steps at 2.
    assert float32.clearance(2.0, 2.0) == pytest.approx(4 * 2.0 ** -22 / 2.0)
    # Far from the origin the steps are coarser, so is the gap.
    assert float32.clearance(1e6, 2.0) > 1e4 * float32.clearance(2.0, 2.0)


def test_valid_in_float64_crossing_in_float32():
    V = _tent(1.0 + 1e-9)           # 1e-9 over face 0: rounds onto it (float32 steps 1.2e-7)
    assert len(self_intersections(V, TENT_F)) == 0
    verdict = float32.check(V, TENT_F)
    assert not verdict.valid and verdict.final_faces.tolist() == [0, 1]
    assert "float32" in verdict.describe(0)
    assert float32.check(_tent(1.0 + 1e-6), TENT_F).valid    # 8 steps over: stays apart


def test_frames_are_judged_one_by_one():
    frames = np.stack([_tent(z) for z in (1.5, 1.0 + 1e-9, 1.2, 1.0 - 1e-3, 1.1)])
    verdict = float32.check(frames[-1], TENT_F, frames)
    assert verdict.final_faces.tolist() == []
    assert verdict.bad_frames.tolist() == [1, 3]              # rounded onto it, and through it
    float32._WINDOW, window = 2, float32._WINDOW              # frames across windows agree
    try:
        assert float32.check(frames[-1], TENT_F, frames).bad_frames.tolist() == [1, 3]
    finally:
        float32._WINDOW = window


def test_a_face_collinear_in_float32_fails():
    V = np.array([[1, 1, 1], [2, 1, 1], [3, 1 + 1e-9, 1], [5, 5, 5], [6, 5, 5], [5, 6, 5.0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    assert len(self_intersections(V, F)) == 0
    assert float32.check(V, F).final_faces.tolist() == [0]   # its corners round onto a line


def test_triangle_distances_match_dense_sampling():
    rng = np.random.default_rng(3)
    P, Q = rng.random((200, 3, 3)), rng.random((200, 3, 3)) + [0.8, 0.0, 0.0]
    got = triangle_distances(P, Q)
    w = rng.dirichlet([1, 1, 1], size=1500)
    sampled = np.array([np.min(np.linalg.norm((w @ p)[:, None] - (w @ q)[None], axis=2))
                        for p, q in zip(P, Q)])
    hit = np.array([len(self_intersections(np.vstack([p, q]), [[0, 1, 2], [3, 4, 5]])) > 0
                    for p, q in zip(P, Q)])
    assert (got[~hit] <= sampled[~hit] + 1e-12).all()         # never above a sampled distance
    assert np.abs(got[~hit] - sampled[~hit]).max() < 0.05     # and close to it


def test_triangle_distances_in_batches_are_those_of_each_pair():
    rng = np.random.default_rng(4)
    P, Q = rng.random((600, 3, 3)), rng.random((600, 3, 3)) + [0.8, 0.0, 0.0]
    one_by_one = [triangle_distances(p[None], q[None])[0] for p, q in zip(P, Q)]
    assert np.array_equal(triangle_distances(P, Q), one_by_one)
    assert triangle_distances(P[:0], Q[:0]).shape == (0,)


def test_pair_gaps_are_a_bound_where_they_say_inf():
    x, topo, first = _two_sheets(1e-3)
    faces = topo.faces
    pairs = np.array([[i, j] for i in range(0, 50, 3) for j in range(50, len(faces), 4)])
    gaps = pair_gaps(x, faces, pairs, 0.01)
    exact = triangle_distances(x[faces[pairs[:, 0]]], x[faces[pairs[:, 1]]])
    assert np.isinf(gaps[exact > 0.011]).sum() > 0
    assert (exact[np.isinf(gaps)] > 0.01).all()               # inf only where truly farther
    assert np.allclose(gaps[np.isfinite(gaps)], exact[np.isfinite(gaps)])


def test_the_guard_keeps_sheets_a_gap_apart():
    x_old, topo, first_b = _two_sheets(1e-3)
    gap = 1e-4
    x = x_old.copy()
    x[first_b:, 2] -= 0.95e-3                                  # 5e-5 over the lower sheet
    assert len(self_intersections(x, topo.faces)) == 0
    mean = float(edge_lengths(x, topo.edges).mean())
    plain = x.copy()
    assert not crossing_guard(x_old, plain, topo, vertex_faces(topo), mean).any()
    reverted = crossing_guard(x_old, x, topo, vertex_faces(topo), mean, gap=gap)
    assert reverted[first_b:].any() and np.array_equal(x[reverted], x_old[reverted])
    # Already nearer than the gap: moving apart is let be, coming closer is not.
    near = x_old.copy()
    near[first_b:, 2] -= 0.95e-3
    apart = near.copy()
    apart[first_b:, 2] += 2e-5
    assert not crossing_guard(near, apart, topo, vertex_faces(topo), mean, gap=gap).any()
    closer = near.copy()
    closer[first_b:, 2] -= 2e-5
    assert crossing_guard(near, closer, topo, vertex_faces(topo), mean, gap=gap).any()


def test_a_small_wrap_is_valid_in_float32_frames_included():
    result = wrap(clouds.paper_box().points, FoilParams(target_vertices=642))
    assert result.valid_in_float32 is True, result.message
    assert float32.check(result.vertices, result.faces, result.frames).valid


def test_a_result_failing_in_float32_is_never_reported_valid(monkeypatch):
    failing = float32.Float32Check(np.array([3, 4]), np.zeros(0, dtype=np.int64))
    monkeypatch.setattr(float32, "check", lambda *args, **kwargs: failing)
    result = wrap(clouds.paper_box().points,
                  FoilParams(resolution=42, subdivisions=0, max_iterations=30))
    assert result.valid_in_float32 is False
    assert "Not valid as Blender holds it (float32): 2 faces" in result.message
