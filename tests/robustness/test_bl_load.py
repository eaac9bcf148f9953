"""Load and limits inside Blender: a 2,000,000-point source is refused before the wrap starts,
the estimate (frames, stride, memory) is shown before a run, and the shape-key writer takes
1,000 frames of a 50,000-vertex foil in bounded memory."""

import resource
import tracemalloc

import bpy
import numpy as np
import pytest

from blhelpers import mesh_object, probe  # noqa: F401 (probe is a fixture)
from foil_addon import job, meshio, panel


def big_cloud(name: str, n: int):
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(n)
    mesh.vertices.foreach_set("co", np.random.default_rng(0).normal(size=3 * n).astype(np.float32))
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def test_two_million_points_are_refused_before_the_wrap_starts(empty_file):
    big_cloud("Scan", 2_000_000)
    with pytest.raises(RuntimeError, match="decimate the cloud"):
        bpy.ops.foil.wrap()
    assert sorted(o.name for o in bpy.data.objects) == ["Scan"] and not job.RUNNING
    assert "Estimate" in panel._estimate(bpy.context, bpy.context.scene.foil)
    assert "over the limit" in panel._estimate(bpy.context, bpy.context.scene.foil)


def test_the_estimate_is_reported_before_the_run(probe):
    op = probe(max_iterations=1000, record_every=1, max_frames=1010)
    kind, message = op._messages[0]
    assert kind == "INFO" and "frames (one every 1 iteration" in message and "MiB" in message
    assert op._job.sim.iteration == 0, "said before the first step"


class Frames:
    """k frames of n vertices made one at a time (frame i is the base moved by i/k)."""

    def __init__(self, base, k):
        self.base, self.k = base, k

    def __len__(self):
        return self.k

    def __iter__(self):
        for i in range(self.k):
            yield self.base + np.float32(i / self.k)


def rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize()


def test_a_thousand_shape_keys_of_fifty_thousand_vertices_in_bounded_memory(empty_file):
    n, k = 50_000, 1000
    base = np.random.default_rng(0).normal(size=(n, 3)).astype(np.float32)
    obj = mesh_object("Foil", base)
    before = rss_bytes()
    tracemalloc.start()
    key = meshio.write_shape_keys(obj, Frames(base, k), [f"iteration_{i:05d}" for i in range(k)],
                                  "Foil keys")
    python_peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    grown = rss_bytes() - before
    keys_bytes = (k + 1) * n * 12
    assert len(key.key_blocks) == k + 1
    assert python_peak < 8 * base.nbytes, "the writer holds about one frame at a time"
    assert grown < 1.5 * keys_bytes + (64 << 20), f"{grown} bytes for {keys_bytes} of keys"
    last = np.empty(3 * n, dtype=np.float32)
    key.key_blocks[-1].points.foreach_get("co", last)
    assert np.allclose(last.reshape(n, 3), base + np.float32((k - 1) / k))
    bpy.data.objects.remove(obj)
