"""The initial foil (Section 3.1-3.2): a Fibonacci lattice on a sphere, faces from its convex hull."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from ..geometry.mesh import orient_outward
from ..geometry.spatial_order import morton_order


def fibonacci_sphere(n: int) -> np.ndarray:
    """(n, 3) unit vectors: phi_i = arccos(1 - 2(i + 0.5)/n), theta_i = pi (1 + sqrt 5) i."""
    i = np.arange(n, dtype=np.float64)
    phi = np.arccos(1.0 - 2.0 * (i + 0.5) / n)
    theta = np.pi * (1.0 + np.sqrt(5.0)) * i
    return np.stack([np.sin(phi) * np.cos(theta), np.sin(phi) * np.sin(theta), np.cos(phi)], axis=1)


def initial_foil(n: int, centre: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward-oriented faces of the lattice sphere of ``n`` points around ``centre``."""
    unit = fibonacci_sphere(n)
    unit = unit[morton_order(unit)]     # numbered along a space-filling curve: the gathers
    faces = ConvexHull(unit).simplices.astype(np.int64)
    faces = orient_outward(unit, faces, np.zeros(3))
    return centre + radius * unit, faces
