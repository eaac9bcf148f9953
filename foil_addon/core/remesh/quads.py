"""What the edge flips and the fin collapses share: the quads around edges, the history a change
is checked against, and the zone of faces a change touches, as a mesh of its own.

Tests: tests/core/test_flips.py and tests/core/test_collapse.py use them through both passes.
"""

from __future__ import annotations

from typing import Callable, Iterable, NamedTuple

import numpy as np

History = Callable[[np.ndarray], Iterable[np.ndarray]]
"""Given vertex ids (u,), yields their positions (u, 3) in each recorded frame."""
Supports = Callable[[np.ndarray], list]
"""Given vertex ids (u,), for each recorded frame: the (u, w) vertices of that frame's coarser
mesh (-1 padded) that make up each id's position, one array shared by the frames of a level, or
None for frames of the final topology."""


class Quads(NamedTuple):
    """Every edge p-q of a closed oriented mesh with its faces f1 = (p, q, c1), f2 = (q, p, c2)."""
    p: np.ndarray
    q: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    f1: np.ndarray
    f2: np.ndarray
    keys: np.ndarray    # key lo * n + hi of the edge p-q (ascending in ``of``)

    @classmethod
    def of(cls, faces: np.ndarray, n: int) -> "Quads":
        faces = np.asarray(faces, dtype=np.int64)     # keys lo * n + hi overflow int32
        tail, head = faces.ravel(), faces[:, [1, 2, 0]].ravel()
        opposite = faces[:, [2, 0, 1]].ravel()
        key = np.minimum(tail, head) * n + np.maximum(tail, head)
        order = np.argsort(key, kind="stable")
        one, two = order[0::2], order[1::2]            # closed: every edge has two half-edges
        return cls(tail[one], head[one], opposite[one], opposite[two], one // 3, two // 3,
                   key[one])

    def take(self, rows: np.ndarray) -> "Quads":
        return Quads(*(a[rows] for a in self))

    def flipped(self) -> tuple[np.ndarray, np.ndarray]:
        """The two faces with the other diagonal c1-c2, in the same orientation."""
        return (np.stack([self.p, self.c2, self.c1], axis=1),
                np.stack([self.q, self.c1, self.c2], axis=1))


def zone_mesh(faces, changed, among):
    """The faces ``among`` with the ``changed`` ones, as a mesh of their own: its vertex ids
    (into ``faces``' vertices), its faces (local ids), and the rows in it of ``changed`` and of
    ``among``."""
    zone = np.union1d(among, changed)
    ids, local = np.unique(faces[zone], return_inverse=True)
    return ids, local.reshape(-1, 3), np.searchsorted(zone, changed), np.searchsorted(zone, among)
