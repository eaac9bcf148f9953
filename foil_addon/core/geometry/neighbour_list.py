"""Verlet neighbour lists: the static points near each moving foil vertex, kept between steps.

The contacts ask, at every step, for the k nearest cloud obstacles within a bound of each free
vertex. A list built at a vertex's position o holds its ``size`` nearest obstacles within
``bound + skin`` (the skin is the caller's): it is complete within ``c`` (the reach, or the farthest listed obstacle when the
list is full). At a position y, an obstacle it lacks is at least ``c - |y - o|`` away, so the
list answers a query exactly while either nothing it lacks can be within the bound
(``c - |y - o| >= bound``) or its k-th nearest is closer than anything it lacks. Only the
vertices for which neither holds query the k-d tree again. Tests:
tests/core/test_neighbour_list.py.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from . import parallel
from .vectors import norms


class NeighbourList:
    """For foil vertices (rows of the positions queried), their nearest points of ``tree``."""

    def __init__(self, tree: cKDTree, size: int, skin: float):
        self.tree = tree
        self.size = min(size, tree.n)
        self.skin = skin
        self.missing = tree.n                    # cKDTree's index for "none"
        # One coordinate array each (gathers of contiguous floats), and a last row at infinity
        # for the missing entries.
        padded = np.vstack([tree.data, np.full((1, 3), np.inf)])
        self.coords = [np.ascontiguousarray(padded[:, i]) for i in range(3)]
        self.origin = np.zeros((0, 3))
        self.ids = np.zeros((0, self.size), dtype=np.int64)
        self.complete = np.zeros(0)              # distance within which each list is complete
        self.builds = 0                          # rows built so far (for the benchmark's skin)

    def _resize(self, n: int) -> None:
        """Rows for ``n`` vertices: a remesh changes their number; a row that now stands for
        another vertex is judged by position, like any other, so nothing else is reset."""
        if n == len(self.origin):
            return
        keep = min(n, len(self.origin))
        origin, ids = np.zeros((n, 3)), np.full((n, self.size), self.missing)
        complete = np.full(n, -np.inf)          # a new row has no list yet
        origin[:keep], ids[:keep] = self.origin[:keep], self.ids[:keep]
        complete[:keep] = self.complete[:keep]
        self.origin, self.ids, self.complete = origin, ids, complete

    def _build(self, x: np.ndarray, rows: np.ndarray, reach: float) -> None:
        dist, idx = self.tree.query(x[rows], k=self.size, distance_upper_bound=reach,
                                    workers=parallel.workers(len(rows)))
        dist, idx = dist.reshape(len(rows), -1), idx.reshape(len(rows), -1)
        self.origin[rows] = x[rows]
        self.ids[rows] = idx
        self.complete[rows] = np.where(np.isfinite(dist[:, -1]), dist[:, -1], reach)
        self.builds += len(rows)

    def _from_lists(self, y: np.ndarray, rows: np.ndarray, k: int, bound: float):
        """The k nearest listed obstacles within ``bound`` of ``y`` (rows' positions), squared
        distances unsorted, and whether the lists can vouch for them."""
        ids = self.ids[rows]
        cx, cy, cz = self.coords
        dx, dy, dz = cx[ids] - y[:, 0, None], cy[ids] - y[:, 1, None], cz[ids] - y[:, 2, None]
        sq = dx * dx + dy * dy + dz * dz
        if k < self.size:
            part = (sq.argmin(axis=1)[:, None] if k == 1
                    else np.argpartition(sq, k - 1, axis=1)[:, :k])
            sq, ids = np.take_along_axis(sq, part, axis=1), np.take_along_axis(ids, part, axis=1)
        sq = np.where(sq < bound * bound, sq, np.inf)
        kth = np.sqrt(sq.max(axis=1))            # inf where fewer than k are within the bound
        slack = self.complete[rows] - norms(y - self.origin[rows])
        return sq, ids, (slack >= bound) | (kth < slack)

    def any_within(self, x: np.ndarray, rows: np.ndarray, bound: float) -> np.ndarray:
        """(len(rows),) whether some point lies strictly within ``bound`` of ``x[rows]``: what
        ``query(x, rows, 1, bound)`` finds finite. Each list's first entry (its nearest at the
        build) is a witness checked with one gather; only the rows it does not vouch for are
        queried (a foil resting on the cloud has a point within an edge nearly everywhere).
        Test: test_neighbour_list.py::test_any_within_is_the_tree_s_answer."""
        self._resize(len(x))
        y = x[rows]
        first = self.ids[rows, 0]
        cx, cy, cz = self.coords
        dx, dy, dz = cx[first] - y[:, 0], cy[first] - y[:, 1], cz[first] - y[:, 2]
        near = dx * dx + dy * dy + dz * dz < bound * bound
        rest = np.flatnonzero(~near)
        if len(rest):
            near[rest] = np.isfinite(self.query(x, rows[rest], 1, bound)[0][:, 0])
        return near

    def query(self, x: np.ndarray, rows: np.ndarray, k: int,
              bound: float) -> tuple[np.ndarray, np.ndarray]:
        """(dist, idx), each (len(rows), k): the ``k`` nearest points within ``bound`` (strictly)
        of ``x[rows]``, in no order, ``inf`` and ``len(points)`` where there are fewer, as
        ``tree.query(x[rows], k, distance_upper_bound=bound)`` gives them."""
        self._resize(len(x))
        k = min(k, self.size)
        y = x[rows]
        sq, ids, sure = parallel.in_slices(                  # each row reads only its list
            lambda part: self._from_lists(y[part], rows[part], k, bound), len(rows))
        stale = np.flatnonzero(~sure)
        if len(stale):
            self._build(x, rows[stale], bound + self.skin)
            sq[stale], ids[stale], again = self._from_lists(y[stale], rows[stale], k, bound)
            left = stale[~again]        # a list full of obstacles tied at its last distance
            if len(left):
                dist, idx = self.tree.query(y[left], k=k, distance_upper_bound=bound)
                sq[left], ids[left] = dist.reshape(len(left), -1) ** 2, idx.reshape(len(left), -1)
        ids = np.where(np.isfinite(sq), ids, self.missing)
        return np.sqrt(sq), ids

