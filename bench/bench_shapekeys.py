"""Time writing a foil's animation into Blender: N shape keys of a V-vertex foil (bpy module).

    .venv/bin/python bench/bench_shapekeys.py                 # 200 keys x 100,000 vertices
    .venv/bin/python bench/bench_shapekeys.py --keys 50 --vertices 20000 --compare-sim

Writes the same object ``foil_addon.api.create_foil_object`` makes for a wrap (mesh, Basis + one
absolute shape key per frame, the eval_time F-curve, vertex group, attributes) from a synthetic
result (a 400 x 250 torus shrinking over the frames), and prints the time of each part. With
``--compare-sim`` it also times a few steps of a FoilSimulation with a foil of the same size, to put
the writing time next to the simulation time it follows (which needs at least one step per key).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from foil_addon import api, meshio  # noqa: E402
from foil_addon.core import FoilParams, FoilSimulation, WrapResult  # noqa: E402
from foil_testkit.testshapes import torus_mesh  # noqa: E402


def synthetic_result(n_vertices: int, n_frames: int) -> WrapResult:
    n_minor = 250 if n_vertices >= 25_000 else 50
    V, F = torus_mesh(1.0, 0.35, n_major=max(3, n_vertices // n_minor), n_minor=n_minor)
    scale = np.linspace(2.0, 1.0, n_frames, dtype=np.float32)
    frames = scale[:, None, None] * V.astype(np.float32)[None]
    fixed = np.zeros(len(V), dtype=bool)
    fixed[::7] = True
    return WrapResult(vertices=V, faces=F, frames=frames, fixed=fixed,
                      stats={"iteration": np.arange(n_frames) * 3}, converged=True,
                      iterations=3 * (n_frames - 1), message="synthetic")


def time_write(result: WrapResult) -> dict:
    bpy.ops.wm.read_homefile(use_empty=True)
    times = {}
    t0 = time.perf_counter()
    obj = api.create_foil_object(bpy.context, result, "bench_foil", frames_per_iteration=0.25)
    times["create_foil_object (all)"] = time.perf_counter() - t0
    # the shape keys alone, on a fresh object with the same mesh
    mesh = bpy.data.meshes.new("keys_only")
    meshio.write_geometry(mesh, result.vertices, result.faces)
    bare = bpy.data.objects.new("keys_only", mesh)
    bpy.context.scene.collection.objects.link(bare)
    t0 = time.perf_counter()
    meshio.write_shape_keys(bare, result.frames, [f"k{i}" for i in range(len(result.frames))], "keys")
    times["shape keys only"] = time.perf_counter() - t0
    assert len(obj.data.shape_keys.key_blocks) == len(result.frames) + 1
    return times


def time_simulation(n_vertices: int, steps: int = 3) -> float:
    rng = np.random.default_rng(0)
    points = rng.normal(size=(20_000, 3))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    sim = FoilSimulation(points, FoilParams(resolution=n_vertices, subdivisions=0))
    sim.step()  # warm-up (factorisations, caches)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return (time.perf_counter() - t0) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--keys", type=int, default=200)
    parser.add_argument("--vertices", type=int, default=100_000)
    parser.add_argument("--compare-sim", action="store_true")
    args = parser.parse_args()

    result = synthetic_result(args.vertices, args.keys)
    n = len(result.vertices)
    print(f"foil: {n} vertices, {len(result.faces)} faces, {args.keys} frames "
          f"({result.frames.nbytes / 1e6:.0f} MB of float32)")
    times = time_write(result)
    for name, seconds in times.items():
        print(f"{name:28s} {seconds:7.2f} s  ({1e3 * seconds / args.keys:6.1f} ms per key)")
    if args.compare_sim:
        step = time_simulation(n)
        print(f"{'simulation step':28s} {step:7.2f} s  -> {args.keys} steps >= {step * args.keys:.0f} s")
    bpy.ops.wm.read_homefile(use_empty=True)


if __name__ == "__main__":
    main()
