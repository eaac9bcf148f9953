"""The input cloud as the simulation sees it: validated, scaled to unit diagonal, merged, indexed,
in space-filling-curve order (``geometry/spatial_order``).

Points that coincide (a scanner's repeated returns) or lie closer than MERGE_DISTANCE are merged
before anything is derived from the spacing: a cloud of 5 points each given 200 times is the cloud
of its 5 points (tests/core/test_degenerate_clouds.py). Near-duplicates are merged too, not only
exact ones: two foil vertices snapped onto points 1e-9 apart would be one point once Blender holds
them in float32 (its rounding is 6e-8 of the box), and such a pair tells nothing about the shape
that the contact thickness (at least 1e-4) does not blur anyway.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..geometry.spatial_order import morton_order

MIN_DISTINCT_POINTS = 4
MERGE_DISTANCE = 1e-6    # unit frame (box diagonal 1): about 16 float32 steps at the box's size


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
    spacing: float          # mean nearest-neighbour distance (unit frame), after the merge
    local_spacing: np.ndarray  # (N,) distance to the 3rd neighbour: how sparse it is here
    source: np.ndarray | None = None       # (N,) the input row each point was taken from,
    merged_into: np.ndarray | None = None  # (rows,) the point each input row joined (None, and
                                           # source None: the identity, kept off the budget)

    @classmethod
    def from_points(cls, points: np.ndarray) -> "Cloud":
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = 0.5 * (lo + hi)
        scale = float(np.linalg.norm(hi - lo))
        unit = (points - centre) / scale
        source, merged_into = merge_close(unit, MERGE_DISTANCE)
        if len(source) < MIN_DISTINCT_POINTS:
            raise ValueError(f"points has only {len(source)} distinct point(s) (points closer than "
                             f"{MERGE_DISTANCE:g} of the bounding-box diagonal count as one); a "
                             f"closed foil needs at least {MIN_DISTINCT_POINTS}.")
        unit = unit[source]
        # Rows in space-filling-curve order (geometry/spatial_order.py): the guard's gathers.
        order = morton_order(unit)
        unit, source = unit[order], source[order]
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        merged_into = rank[merged_into]
        if np.array_equal(source, np.arange(len(points))):
            source = merged_into = None
        _refuse_a_line(unit)
        tree = cKDTree(unit)
        k = min(len(unit), 4)
        dist, _ = tree.query(unit, k=k)         # column 0 is the point itself
        return cls(unit, centre, scale, tree, float(dist[:, 1].mean()), dist[:, k - 1].copy(),
                   source, merged_into)

    def to_input_rows(self, index: np.ndarray) -> np.ndarray:
        """Point indices (-1: none) as rows of the input array."""
        index = np.asarray(index)
        if self.source is None:
            return index.copy()
        return np.where(index >= 0, self.source[np.maximum(index, 0)], -1)

    def over_input_rows(self, per_point: np.ndarray) -> np.ndarray:
        """A per-point array as one per input row (merged rows share their point's value)."""
        return per_point.copy() if self.merged_into is None else per_point[self.merged_into]

    def to_unit(self, x: np.ndarray) -> np.ndarray:
        return (x - self.centre) / self.scale

    def to_cloud(self, x: np.ndarray) -> np.ndarray:
        return x * self.scale + self.centre


def merge_close(unit: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(kept input rows, in order; for each input row the kept point it joins): points in one
    grid cell of side ``radius`` are one, then cells whose kept points lie within ``radius`` join
    (chains too). The grid first keeps the pair search bounded however many points coincide."""
    cells = np.floor(unit / radius).astype(np.int64)
    _, first, cell_of = np.unique(cells, axis=0, return_index=True, return_inverse=True)
    cell_of = cell_of.ravel()
    pairs = cKDTree(unit[first]).query_pairs(radius, output_type="ndarray")
    n = len(first)
    if len(pairs):
        graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, group = connected_components(graph, directed=False)
    else:
        group = np.arange(n)
    lead = np.full(group.max() + 1, len(unit), dtype=np.int64)
    np.minimum.at(lead, group, first)                  # each group's earliest input row
    order = np.argsort(lead)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return lead[order], rank[group[cell_of]]


def _refuse_a_line(unit: np.ndarray) -> None:
    """A cloud along one line (within MERGE_DISTANCE) encloses nothing: the foil would have to
    flatten into a needle and pass through itself. Raise a ValueError that says so. (A flat
    cloud is fine: the foil becomes a pillow around it.)"""
    centred = unit - unit.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    across = centred - np.outer(centred @ axis, axis)
    width = float(np.sqrt(np.einsum("ij,ij->i", across, across).max()))
    if width < MERGE_DISTANCE:
        raise ValueError(f"all {len(unit)} distinct points lie on one line (they stray "
                         f"{width:.2g} of the bounding-box diagonal from it): a foil needs points "
                         f"that span at least a plane.")
