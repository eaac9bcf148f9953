"""Blender's own tools as benchmark peers (bench/blender_methods.py), each run as bench/run.py runs
it: a worker process on the interpreter its ``runtime`` names, here on a 300-point sphere."""

from __future__ import annotations

import importlib.util
import os
import sys

import numpy as np
import pytest

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

import cases  # noqa: E402
import run  # noqa: E402
from methods import METHODS  # noqa: E402

pytestmark = pytest.mark.skipif(importlib.util.find_spec("bpy") is None,
                                reason="bpy is not installed in this Python")
BLENDER = ("gn_volume", "shrinkwrap", "gn_sdf")


@pytest.fixture(scope="module")
def sphere_cloud(tmp_path_factory):
    path = tmp_path_factory.mktemp("blender_peers") / "sphere-300.npz"
    np.savez(path, **run.make_cloud(cases.cloud("sphere"), 300, 0.0, cases.SEED))
    return str(path)


def _run(method, cloud):
    assert METHODS[method].runtime == "project"       # run.py gives it the Python with bpy
    prefix = cloud[:-4] + "--" + method
    rec = run.run_worker(sys.executable, method, cloud, prefix, timeout=120, metrics=False)
    return rec, prefix


@pytest.mark.parametrize("method", ["gn_volume", "shrinkwrap"])
def test_blender_peer_returns_a_closed_mesh_around_the_cloud(method, sphere_cloud):
    rec, prefix = _run(method, sphere_cloud)
    assert rec["status"] == "ok", rec
    mesh = np.load(prefix + ".mesh.npz")
    V, F = mesh["vertices"], mesh["faces"]
    assert len(F) > 0 and F.shape[1] == 3 and F.max() < len(V) and rec["faces"] == len(F)
    r = np.linalg.norm(V, axis=1)                     # the unit sphere's cloud, centred at 0
    assert 0.8 < np.median(r) < 1.2, (method, np.median(r))
    import metrics

    assert metrics.closed_parts(F)["closed_components"] >= 1


def test_sdf_grid_nodes_need_blender_5(sphere_cloud):
    import bpy

    rec, prefix = _run("gn_sdf", sphere_cloud)
    if bpy.app.version >= (5, 0, 0):
        assert rec["status"] == "ok" and rec["faces"] > 0, rec
    else:
        assert rec["status"] == "not run" and rec["reason"].startswith("unavailable"), rec
        assert bpy.app.version_string in rec["reason"]


def test_shrinkwrap_on_a_point_cloud_moves_only_with_nearest_vertex(sphere_cloud):
    """Why the benchmark uses Nearest Vertex: the other modes need faces on the target."""
    import blender_methods

    cloud = np.load(sphere_cloud)
    points, ctx = cloud["points"], {"spacing": float(cloud["spacing"])}
    start = 1.05 * np.max(np.linalg.norm(points - 0.5 * (points.min(0) + points.max(0)), axis=1))
    for mode, moves in (("NEAREST_VERTEX", True), ("NEAREST_SURFACEPOINT", False)):
        out = blender_methods.shrinkwrap(points, ctx, mode)
        r = np.linalg.norm(out.vertices - 0.5 * (points.min(0) + points.max(0)), axis=1)
        assert (np.max(np.abs(r - start)) > 0.02 * start) == moves, (mode, r.min(), r.max())


def test_icosphere_matches_the_foils_vertex_count():
    import blender_methods

    assert blender_methods.icosphere_subdivisions(2_000) == 5      # 2,562 vertices for ~1,500
    assert blender_methods.icosphere_subdivisions(20_000) == 6     # 10,242 for ~15,000
