"""Blender's own Suzanne (``bpy.ops.mesh.primitive_monkey_add``) as a dense cloud: points sampled
area-uniformly on its triangles, then wrapped. Suzanne stays in the file, hidden from the renders.

    python demo_scenes/suzanne.py [--out DIR] [--resolution 640x480]
    blender -b --python demo_scenes/suzanne.py -- [--out DIR]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root

import numpy as np  # noqa: E402

from demo_scenes._common import DemoScene, hide_reference, main, points_object  # noqa: E402
from foil_addon.core import FoilParams
from foil_testkit import clouds

POINTS = 5000
SEED = 7


def triangles(obj) -> tuple[np.ndarray, np.ndarray]:
    """World-space vertices and triangles of a mesh object (its loop triangulation)."""
    mesh = obj.data
    mesh.calc_loop_triangles()
    co = np.empty(3 * len(mesh.vertices), dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    tris = np.empty(3 * len(mesh.loop_triangles), dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", tris)
    V = co.reshape(-1, 3) @ np.array(obj.matrix_world)[:3, :3].T + np.array(obj.matrix_world)[:3, 3]
    return V, tris.reshape(-1, 3)


def build(context):
    import bpy
    bpy.ops.mesh.primitive_monkey_add(size=2.0, location=(0.0, 0.0, 0.0))
    monkey = context.active_object
    monkey.name = "Suzanne"
    context.view_layer.update()
    V, F = triangles(monkey)
    cloud = clouds.from_mesh(V, F, POINTS, seed=SEED, name="suzanne")
    hide_reference(monkey)
    return points_object(context, "Suzanne_cloud", cloud.points)


SCENE = DemoScene(
    name="suzanne",
    title=f"Suzanne, {POINTS} points sampled area-uniformly",
    build=build,
    params=FoilParams(target_vertices=2562, max_iterations=1500),
    view=(-62.0, 18.0),
    wire=False,
)

if __name__ == "__main__":
    main(SCENE)
