"""What the foil rests on at one level: cloud points plus the strings between neighbours.

A membrane pinned at isolated points collapses between them, and one resting on bare points slips
through the gaps. Joining every point to its nearest neighbours with a string (sampled as a row of
obstacle points) closes the gaps at the scale of the local spacing: the foil spans the holes of this
net under tension, as a foil stretched over a wire frame does, and still enters every concavity
wider than the spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from ..geometry.vectors import norms

STRING_NEIGHBOURS = 6
TIE_DECIMALS = 12      # distances equal to this many decimals (unit frame) are tied
TIE_WIDTH = 12         # neighbours looked at beyond the k-th where there is a tie at the cut
MAX_OBSTACLES = 6_000_000


@dataclass(frozen=True)
class Obstacles:
    points: np.ndarray     # (o, 3) every obstacle: real points first, then string samples
    tree: cKDTree
    real: np.ndarray       # (r, 3) the real cloud points among them (snapping targets)
    real_tree: cKDTree
    real_ids: np.ndarray   # (r,) their indices in the cloud


def neighbour_strings(points: np.ndarray, k: int = STRING_NEIGHBOURS) -> np.ndarray:
    """(s, 2) undirected edges of the symmetric k-nearest-neighbour graph, duplicates removed.

    Where neighbours tie at the k-th distance (a grid's or a box's equal spacings), the lower
    indices are taken: the cloud's rows are in curve order, the same at any scale, whereas the
    k-d tree's choice among ties follows rounding, which differs with scale
    (tests/core/test_wrap.py::test_same_shape_in_millimetres_and_kilometres)."""
    n = len(points)
    tree = cKDTree(points)
    width = min(k + 2, n)                     # the point itself, k neighbours, the next one
    dist, idx = tree.query(points, k=width)
    dist, idx = dist.reshape(n, -1), idx.reshape(n, -1)
    if width > k + 1:
        level = np.round(dist, TIE_DECIMALS)  # unit frame: equal to 1e-12 is a tie
        tied = np.flatnonzero(level[:, k] == level[:, k + 1])
        if len(tied):                         # a tie at the cut: every neighbour in it, by index
            wide = min(k + 1 + TIE_WIDTH, n)
            d_tied, i_tied = tree.query(points[tied], k=wide)
            order = np.lexsort((i_tied, np.round(d_tied, TIE_DECIMALS)), axis=-1)
            idx[tied] = np.take_along_axis(i_tied, order, axis=1)[:, :width]
    rows = np.repeat(np.arange(n), min(k, width - 1))
    cols = idx[:, 1:k + 1].ravel()
    low, high = np.minimum(rows, cols), np.maximum(rows, cols)
    keep = low != high
    # One int64 key a pair: ``np.unique`` on rows (axis=0) sorts a structured view, several
    # times slower for the same sorted pairs (0.26 s of a 20k run's level builds).
    key = np.unique(low[keep].astype(np.int64) * n + high[keep])
    return np.stack([key // n, key % n], axis=1)


def sample_strings(points: np.ndarray, strings: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` along each string, endpoints excluded."""
    a, b = points[strings[:, 0]], points[strings[:, 1]]
    count = np.maximum(np.ceil(norms(b - a) / step).astype(np.int64) - 1, 0)
    total = int(count.sum())
    if total > MAX_OBSTACLES:
        count = np.minimum(count, max(1, MAX_OBSTACLES // max(len(strings), 1)))
        total = int(count.sum())
    if total == 0:
        return np.empty((0, 3))
    owner = np.repeat(np.arange(len(strings)), count)
    first = np.cumsum(count) - count
    t = (np.arange(total) - np.repeat(first, count) + 1) / np.repeat(count + 1, count)
    return a[owner] + t[:, None] * (b[owner] - a[owner])


def build_obstacles(points: np.ndarray, ids: np.ndarray, step: float) -> Obstacles:
    """Obstacles for the cloud subset ``ids``, strings sampled every ``step``."""
    real = points[ids]
    samples = sample_strings(real, neighbour_strings(real), step)
    every = np.concatenate([real, samples]) if len(samples) else real
    real_tree = cKDTree(real)
    return Obstacles(every, cKDTree(every), real, real_tree, ids)
