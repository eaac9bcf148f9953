"""An order of points along a space-filling curve: rows near in the arrays are near in space.

The enclosure guard, the contacts and the mend gather each point's candidate faces from tables of
the whole foil. In a scan's input order (or a sampler's random one) consecutive points fetch rows
far apart in memory, and on a large foil that costs more than the arithmetic; sorted along a
Morton (Z-order) curve, consecutive points mostly share their faces. The cloud's points and the
initial sphere's vertices are kept in this order (a subdivision's midpoints follow the order of
their edges' first vertex, so the finer levels inherit it). Test: tests/core/test_spatial_order.py.
"""

from __future__ import annotations

import numpy as np

BITS = 21           # per axis (63 in all): a cell 4.8e-7 of the box's side, under MERGE_DISTANCE
SHIFT = 0.381966    # of a cell: the grid is offset so that the box's centre, its sides and their
                    # simple fractions (a symmetric cloud's coordinates) lie inside cells, not on
                    # their bounds, where rounding at another scale would move them across


def _spread(q: np.ndarray) -> np.ndarray:
    """The BITS bits of each ``q`` moved to every third place."""
    q = q.astype(np.int64) & 0x1FFFFF
    q = (q | (q << 32)) & 0x1F00000000FFFF
    q = (q | (q << 16)) & 0x1F0000FF0000FF
    q = (q | (q << 8)) & 0x100F00F00F00F00F
    q = (q | (q << 4)) & 0x10C30C30C30C30C3
    q = (q | (q << 2)) & 0x1249249249249249
    return q


def morton_order(points: np.ndarray) -> np.ndarray:
    """(n,) the order of ``points`` (n, 3) along the Z-order curve of their bounding box, ties
    (points in one cell) by their coordinates: the same points in any row order are put in the
    same order."""
    lo = points.min(axis=0)
    size = float((points.max(axis=0) - lo).max()) or 1.0
    q = np.minimum(((points - lo) / size * (1 << BITS) + SHIFT).astype(np.int64), (1 << BITS) - 1)
    key = _spread(q[:, 0]) | (_spread(q[:, 1]) << 1) | (_spread(q[:, 2]) << 2)
    order = np.argsort(key, kind="stable")
    if np.any(key[order[1:]] == key[order[:-1]]):      # only points closer than a cell
        order = np.lexsort((points[:, 2], points[:, 1], points[:, 0], key))
    return order
