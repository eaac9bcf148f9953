"""An independent checker on what Blender holds: ``mathutils.bvhtree.BVHTree.overlap`` (what the
3D-Print Toolbox's intersection check uses) on the foil object the add-on creates, its final mesh
and every shape key, and the exact test (``geometry.float32.check``) on the same float32 data and
on every recorded frame. The benchmark's 2k clouds of the noisy tier (bench/cases.py: Gaussian
noise of 0.5% of the true surface's diagonal, as bench/run.py's make_cloud adds it) and a clean one.
"""

import bpy
import numpy as np
import pytest
from mathutils.bvhtree import BVHTree

from foil_addon import api, meshio
from foil_addon.core import wrap
from foil_addon.core.geometry import float32
from foil_addon.core.geometry.quality import enclosure
from foil_addon.core.simulation import ENCLOSURE_ALLOWANCE
from foil_testkit import clouds
from tests.core.test_exact_intersect import _rational_apart

CASES = [("sphere", 0.005), ("torus", 0.005), ("stanford-bunny", 0.005), ("fandisk", 0.005),
         ("stanford-bunny", 0.0)]


def benchmark_cloud(name: str, noise: float, n: int = 2000, seed: int = 0) -> np.ndarray:
    """bench/run.py's make_cloud for one of its clouds (that module may not be imported here)."""
    if name in ("sphere", "torus"):
        cloud = getattr(clouds, name)(n=n, seed=seed)
    else:
        try:
            cloud = clouds.load_model(name, n=n, seed=seed)
        except FileNotFoundError as exc:
            pytest.skip(str(exc))
    points = np.asarray(cloud.points, dtype=np.float64)
    truth = np.asarray(cloud.true_vertices, dtype=np.float64)
    diagonal = float(np.linalg.norm(np.ptp(truth if len(truth) else points, axis=0)))
    if noise:
        rng = np.random.default_rng(seed + 1_000_003)
        points = points + rng.normal(scale=noise * diagonal, size=points.shape)
    return points


def overlapping(co: np.ndarray, faces: np.ndarray) -> list:
    """Blender's own self-overlap of the triangles, less its round-off. It skips pairs sharing an
    edge and reports a pair sharing a vertex when its float32 intersection segment is longer than
    sqrt(epsilon): pieces of one flat face (a coarse frame on the final topology) get segments of
    round-off, up to 1e-6 of the box, so epsilon is (1e-5 of the diagonal) squared (the 3D-Print
    Toolbox uses 1e-5 itself). Nearly coplanar pairs sharing a vertex can still come out (seen
    on the 20k clouds); such a pair is kept only unless rational arithmetic shows that neither
    edge opposite the shared vertex meets the other face (then they meet only there). Pairs
    sharing no vertex are kept as Blender reports them."""
    epsilon = (1e-5 * float(np.linalg.norm(np.ptp(co, axis=0)))) ** 2
    tree = BVHTree.FromPolygons(co.tolist(), faces.tolist(), all_triangles=True, epsilon=epsilon)
    kept = []
    for a, b in tree.overlap(tree):
        shared = set(faces[a].tolist()) & set(faces[b].tolist())
        if len(shared) != 1 or not all(
                _rational_apart(co[[u, w, w]], co[g])
                for f, g in ((faces[a], faces[b]), (faces[b], faces[a]))
                for u, w in [[v for v in f.tolist() if v not in shared]]):
            kept.append((a, b))
    return kept


def shape_key_positions(mesh) -> list[np.ndarray]:
    out = []
    for block in mesh.shape_keys.key_blocks:
        co = np.empty(len(block.data) * 3, dtype=np.float32)
        block.data.foreach_get("co", co)
        out.append(co.reshape(-1, 3))
    return out


@pytest.mark.parametrize("name, noise", CASES)
def test_foil_object_has_no_overlap_in_blender(empty_file, name, noise):
    points = benchmark_cloud(name, noise)
    result = wrap(points)
    obj = api.create_foil_object(bpy.context, result, "Foil")
    co = meshio.read_positions(obj.data)
    faces = meshio.read_faces(obj.data)
    assert co.dtype == np.float32 and np.array_equal(faces, result.faces)
    assert overlapping(co, faces) == [], "Blender finds the final foil intersecting itself"
    keys = shape_key_positions(obj.data)
    assert len(keys) >= 2
    bad = [k for k, frame in enumerate(keys) if overlapping(frame, faces)]
    assert bad == [], f"Blender finds shape keys {bad} of {len(keys)} intersecting themselves"
    assert float32.check(co, faces, keys).valid
    assert float32.check(result.vertices, result.faces, result.frames).valid
    assert result.valid_in_float32, result.message
    # The enclosure guard lets a point be ENCLOSURE_ALLOWANCE (1e-4 of the diagonal) outside, and
    # many sit right at it: float32 moves the surface by 1e-8 of the diagonal more.
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    inside = enclosure(co.astype(np.float64), faces, points, (ENCLOSURE_ALLOWANCE + 1e-6) * diagonal)
    assert inside.all(), f"{int((~inside).sum())} points outside the float32 foil"


def test_the_checker_sees_the_noisy_bunny_crossing():
    """The shared case (issue 40): a patch of the foil that crossed itself by 3e-9, as float32."""
    from pathlib import Path
    data = np.load(Path(__file__).parents[1] / "core" / "data" / "noisy_bunny_crossing_patch.npz")
    pairs = overlapping(data["vertices"].astype(np.float32), data["faces"])
    found = np.unique(data["face_ids"][np.array(pairs).ravel()])
    assert found.tolist() == sorted(data["crossing_faces"].tolist())
