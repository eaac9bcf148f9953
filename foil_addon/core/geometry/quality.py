"""Mesh validation for the simulation, the tests and the benchmarks: one import for all checks.

Topology lives in ``topology``, self-intersection in ``intersect`` (exact tests in ``tritri``),
winding numbers in ``winding``, distances and sampling in ``distance``; the small per-face
measures and the enclosure test are here.
"""

from __future__ import annotations

import numpy as np

from .distance import (SurfaceDistance, chamfer_hausdorff, face_areas, point_mesh_distance,
                       sample_surface)
from .intersect import has_self_intersection, intersecting_faces, self_intersections
from .topology import MeshTopology, edge_topology, unique_edges
from .vectors import cross, norms
from .winding import winding_numbers, winding_numbers_exact

__all__ = [
    "MeshTopology", "SurfaceDistance", "bbox_diagonal", "chamfer_hausdorff", "degenerate_faces",
    "edge_topology", "enclosure", "face_areas", "has_self_intersection", "intersecting_faces",
    "point_mesh_distance", "sample_surface", "self_intersections", "smallest_angle",
    "triangle_min_angles",
    "unique_edges", "winding_numbers", "winding_numbers_exact",
]


def _corners(V, F):
    T = np.asarray(V, dtype=np.float64)[np.asarray(F, dtype=np.int64).reshape(-1, 3)]
    return T, T[:, [1, 2, 0]] - T, T[:, [2, 0, 1]] - T  # corners, edges to next and previous


def triangle_min_angles(V, F) -> np.ndarray:
    """Smallest interior angle of each face in degrees (m,); 0 for degenerate faces."""
    _, to_next, to_prev = _corners(V, F)
    twice_area = norms(cross(to_next, to_prev))
    dot = np.einsum("fck,fck->fc", to_next, to_prev)
    return np.degrees(np.arctan2(twice_area, dot)).min(axis=1)


def smallest_angle(V, F) -> float:
    """The least interior angle over all faces, in degrees (0 with a degenerate face): the
    angle opposite each face's shortest edge (law of sines), one arctan per face, for the
    statistics of every recorded frame (test_quality.py::test_smallest_angle_of_a_mesh)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if len(F) == 0:
        return float("nan")
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    ab, ac = b - a, c - a
    bc = c - b
    sq = [np.einsum("ij,ij->i", e, e) for e in (ab, ac, bc)]
    shortest = np.minimum(np.minimum(sq[0], sq[1]), sq[2])
    # At the corner opposite the shortest edge s, the other two edges p and q have the dot
    # product (p^2 + q^2 - s^2) / 2: no cancellation, as s is the shortest.
    along = 0.5 * (sq[0] + sq[1] + sq[2] - 2.0 * shortest)
    angle = np.arctan2(norms(cross(ab, ac)), along)
    return float(np.degrees(angle.min()))


def degenerate_faces(V, F, rel_tol: float = 1e-12) -> np.ndarray:
    """(m,) bool: a repeated vertex index, or twice the area <= rel_tol * longest edge squared."""
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    _, to_next, to_prev = _corners(V, F)
    double_area = norms(cross(to_next[:, 0], to_prev[:, 0]))
    longest_sq = np.einsum("fck,fck->fc", to_next, to_next).max(axis=1)
    repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    return repeated | (double_area <= rel_tol * longest_sq)


def bbox_diagonal(P) -> float:
    """Length of the axis-aligned bounding-box diagonal: the scale every tolerance is relative to."""
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    return float(np.linalg.norm(P.max(axis=0) - P.min(axis=0))) if len(P) else 0.0


def enclosure(V, F, P, surface_tol: float) -> np.ndarray:
    """(p,) bool: point inside the mesh (winding >= 0.5) or within surface_tol of its surface."""
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    inside = winding_numbers(V, F, P) >= 0.5  # cheap deep inside, where distances are costly
    rest = np.flatnonzero(~inside)
    if len(rest):
        inside[rest] = point_mesh_distance(V, F, P[rest]) <= surface_tol
    return inside
