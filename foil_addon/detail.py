"""Detail Size: the artist's control for the foil's resolution, in scene units like the Remesh
modifier's voxel size, turned into the core's ``target_vertices``.

A closed mesh of near-equilateral triangles with edge h has about 2 faces per vertex, so
A = 2 V (sqrt(3) / 4) h^2 and V = A / (0.866 h^2). The wrapped surface's area A is guessed before
the run from the source's evaluated bounding box: the geometric mean of the box's own area and
that of the ellipsoid inscribed in it (Thomsen's formula, within 1.1 %), exact within 1.4x for a
box and for a sphere alike. On a box wrapped at h = 0.6, 0.35 and 0.2 the mean edges came out
0.72, 0.42 and 0.26 (tests/blender/test_bl_detail.py).
"""

from __future__ import annotations

import numpy as np

from .core.params import meta

_P = 1.6075  # Thomsen's exponent


def ellipsoid_area(size: np.ndarray) -> float:
    """Surface area of the ellipsoid inscribed in a box of edge lengths ``size``."""
    a, b, c = np.maximum(np.asarray(size, dtype=np.float64) / 2, 1e-12)
    return float(4 * np.pi * (((a * b) ** _P + (a * c) ** _P + (b * c) ** _P) / 3) ** (1 / _P))


def surface_area_guess(size) -> float:
    """The wrapped surface's area for a source whose bounding box has edge lengths ``size``."""
    a, b, c = np.asarray(size, dtype=np.float64)
    box = 2 * (a * b + a * c + b * c)
    return float(np.sqrt(box * ellipsoid_area(size)))


def world_box_size(objects, depsgraph) -> np.ndarray:
    """Edge lengths of the world-space box around ``objects``' evaluated bounding boxes."""
    corners = []
    for obj in objects:
        obj_eval = obj.evaluated_get(depsgraph)
        local = np.array([tuple(c) for c in obj_eval.bound_box], dtype=np.float64)
        m = np.array(obj_eval.matrix_world, dtype=np.float64)
        corners.append(local @ m[:3, :3].T + m[:3, 3])
    world = np.concatenate(corners)
    return world.max(axis=0) - world.min(axis=0)


def target_vertices(area: float, detail_size: float) -> int:
    """Foil vertices that give edges of about ``detail_size`` on a surface of ``area``, within
    the core's range for target_vertices."""
    info = meta("target_vertices")
    wanted = area / (0.866 * max(detail_size, 1e-12) ** 2)
    return int(np.clip(round(wanted), info.min, info.max))
