"""A few cloud points that answer for their neighbours while the foil floats high above them.

A floating level's foil rests about 0.3 edges off the points and moves a good part of that in a
step, so the enclosure guard would test nearly every point every step. But a point ``c`` that lies
``d`` inside the foil has the ball of radius ``d`` around it inside the foil too: a point ``p``
nearer to ``c`` than that is inside without a test, at least ``d - |p - c|`` deep. So the cloud
is cut into cubes, the first point of each is a representative, and every point is given its
nearest representative. Test: tests/core/test_cover.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry.vectors import norms

COVER_EDGES = 0.3     # cube side, in foil edges (the floating thickness is 0.3 edges)
WORTH_IT = 0.5        # a cover keeping more of the points than this saves too few tests


@dataclass(frozen=True)
class Cover:
    rep: np.ndarray       # (n,) each point's representative (a representative is its own)
    gap: np.ndarray       # (n,) each point's distance to it


def cube_cover(points: np.ndarray, side: float) -> Cover | None:
    """The first point (in row order) of each cube of ``side`` is a representative; every point
    is given its nearest one. None when the representatives would be more than WORTH_IT of the
    points (cubes smaller than the spacing)."""
    cells = np.floor((points - points.min(axis=0)) / side).astype(np.int64)
    span = cells.max(axis=0) + 1
    key = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]   # one integer a cube
    first = np.unique(key, return_index=True)[1]
    if len(first) > WORTH_IT * len(points):
        return None
    rep = first[cKDTree(points[first]).query(points)[1]]
    rep[first] = first     # a tie at distance zero (a repeated point) may pick another
    return Cover(rep, norms(points - points[rep]))
