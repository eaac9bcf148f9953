"""The input cloud as the simulation sees it: validated, scaled to unit diagonal, indexed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

MIN_DISTINCT_POINTS = 4


def validate_points(points) -> np.ndarray:
    """Return an (N, 3) float64 copy, or raise ValueError saying what is wrong and how to fix it."""
    try:
        arr = np.array(points, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"points must be an (N, 3) array of numbers: {exc}") from None
    if arr.size == 0:
        raise ValueError("points is empty: give at least 4 distinct points as an (N, 3) array.")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {arr.shape}; pass x, y, z columns only.")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ValueError(f"{int(bad.sum())} of {len(arr)} points have NaN or infinite coordinates "
                         f"(first at row {int(np.flatnonzero(bad)[0])}); remove them first.")
    distinct = len(np.unique(arr, axis=0))
    if distinct < MIN_DISTINCT_POINTS:
        raise ValueError(f"points has only {distinct} distinct point(s); a closed foil needs at least "
                         f"{MIN_DISTINCT_POINTS}.")
    return arr


@dataclass
class Cloud:
    """The cloud scaled into the unit frame: ``unit = (points - centre) / scale``."""

    points: np.ndarray      # (N, 3) unit-frame coordinates
    centre: np.ndarray
    scale: float            # bounding-box diagonal in cloud units
    tree: cKDTree
    spacing: float          # mean nearest-neighbour distance (unit frame), duplicates ignored
    local_spacing: np.ndarray  # (N,) distance to the 3rd distinct neighbour: how sparse it is here

    @classmethod
    def from_points(cls, points: np.ndarray) -> "Cloud":
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = 0.5 * (lo + hi)
        scale = float(np.linalg.norm(hi - lo))
        unit = (points - centre) / scale
        tree = cKDTree(unit)
        k = min(len(unit), 16)
        dist, _ = tree.query(unit, k=k)
        dist = np.where(dist > 1e-12, dist, np.inf)
        dist.sort(axis=1)
        nearest = dist[:, 0]
        spacing = float(np.mean(nearest[np.isfinite(nearest)]))
        third = dist[:, min(2, k - 1)]
        third = np.where(np.isfinite(third), third, np.nanmax(np.where(np.isfinite(dist), dist, np.nan)))
        return cls(unit, centre, scale, tree, spacing, third)

    def to_unit(self, x: np.ndarray) -> np.ndarray:
        return (x - self.centre) / self.scale

    def to_cloud(self, x: np.ndarray) -> np.ndarray:
        return x * self.scale + self.centre
