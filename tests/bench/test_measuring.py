"""The figures' worker processes: many meshes per process, a limit per mesh, failures reported."""

from __future__ import annotations

import os
import sys

import numpy as np

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

import metrics  # noqa: E402
from measuring import MetricsServers  # noqa: E402

from run import thread_env  # noqa: E402

from foil_testkit.testshapes import icosphere  # noqa: E402

ONE_THREAD = thread_env(1)


def _saved(tmp_path, name, V, F, points):
    cloud = tmp_path / f"{name}.npz"
    np.savez(cloud, points=points, diag=float(np.linalg.norm(np.ptp(points, axis=0))),
             true_vertices=V, true_faces=F)
    prefix = str(tmp_path / name)
    np.savez(prefix + ".mesh.npz", vertices=V, faces=F)
    return str(cloud), prefix


def test_meshes_in_a_row_share_one_process_and_get_their_own_figures(tmp_path):
    servers = MetricsServers(sys.executable, ONE_THREAD, str(tmp_path))
    with servers:
        got = []
        for k, radius in enumerate((1.0, 2.0)):
            V, F = icosphere(2, radius)
            got.append((servers.measure(*_saved(tmp_path, f"m{k}", V, F, V * 0.99), 120),
                        metrics.measure(V, F, V * 0.99, (V, F),
                                        float(np.linalg.norm(np.ptp(V, axis=0))))))
        assert len(servers._started) == 1
    for rec, direct in got:
        assert rec["metrics_status"] == "ok"
        for key in ("faces", "closed", "genus", "enclosed", "on_surface", "min_angle_p5",
                    "self_intersections"):
            assert rec["metrics"][key] == direct[key], key
        assert rec["metrics"]["point_dist_mean"] > 0
    assert all(p.poll() is not None for p in servers._started)   # ended with the block


def test_a_mesh_over_its_limit_is_cut_and_the_next_one_gets_a_new_process(tmp_path):
    V, F = icosphere(6)                              # 40,962 vertices: seconds of figures
    big = _saved(tmp_path, "big", V, F, V)
    small = _saved(tmp_path, "small", *icosphere(1), icosphere(1)[0])
    with MetricsServers(sys.executable, ONE_THREAD, str(tmp_path)) as servers:
        cut = servers.measure(*big, 0.5)
        after = servers.measure(*small, 120)
        assert len(servers._started) == 2 and servers._started[0].poll() is not None
    assert cut["metrics_status"].startswith("timeout: figures unfinished")
    assert after["metrics_status"] == "ok" and after["metrics"]["faces"] == 80


def test_an_unreadable_mesh_fails_with_its_reason_and_the_process_goes_on(tmp_path):
    cloud, prefix = _saved(tmp_path, "good", *icosphere(1), icosphere(1)[0])
    with open(str(tmp_path / "bad.mesh.npz"), "w") as fh:
        fh.write("not a mesh")
    with MetricsServers(sys.executable, ONE_THREAD, str(tmp_path)) as servers:
        bad = servers.measure(cloud, str(tmp_path / "bad"), 120)
        good = servers.measure(cloud, prefix, 120)
        assert len(servers._started) == 1
    assert bad["metrics_status"].startswith("failed: ") and "metrics" not in bad
    assert good["metrics_status"] == "ok"
