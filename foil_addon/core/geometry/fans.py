"""Vertex fans that lie over their tangent plane as one sheet: faces meeting only there are apart.

Two faces that share one vertex ``v`` and nothing else can meet elsewhere only if ``v``'s fan
folds over itself. Seen along a direction ``n``, a fan whose faces all turn the same way (each
corner's projected angle strictly positive) and whose corners' angles add up to less than 3 pi
(so exactly 2 pi: a closed ring of positive angles winds a whole number of times) covers the
plane around ``v`` once. Each face then lies over its own sector, and two faces that do not
share an edge can meet only above ``v`` itself. On a settled foil nearly every vertex is such a
fan, and most of the candidate pairs of a full self-intersection test are faces sharing a
vertex: the exact test leaves those out (``intersect.pairs_intersect``).

Rigour: the signs are required with a margin far beyond their round-off (which is relative to
the edges, as the edges are differences of coordinates), the angle sum is only compared with
3 pi, and a vertex counts only where its link is whole (every neighbour entered as often as it
is left, so the faces around it form closed rings). Anything else (an open or pinched fan, a
face seen edge-on, a repeated corner) is tested as before.
Test: test_fans.py.
"""

from __future__ import annotations

import numpy as np

from .vectors import dot3

SIGN_MARGIN = 1e-9   # a projected corner counts as turned the fan's way beyond this share of
                     # its two edges' product (its round-off is below 1e-14 of it)
_UNDERFLOW = 16.0 * np.finfo(np.float64).tiny


def single_sheet_fans(V: np.ndarray, F: np.ndarray, at: np.ndarray | None = None) -> np.ndarray:
    """(len(V),) bool: vertices whose fan covers the plane around them once, seen along their
    area-weighted normal. A vertex of no face is False; with ``at`` (vertex ids), only those
    are looked at (the others False). Coordinates in columns, each face's corners gathered
    once: gathering (n, 3) rows for every corner took twice the time."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    n = len(V)
    if at is not None:
        wanted = np.zeros(n, dtype=bool)
        wanted[at] = True
        return wanted & single_sheet_fans(V, F[wanted[F].any(axis=1)])
    if len(F) == 0:
        return np.zeros(n, dtype=bool)
    columns = [np.ascontiguousarray(V[:, k]) for k in range(3)]
    p = [[c[F[:, k]] for c in columns] for k in range(3)]         # corner k: x, y, z
    side = [_minus(p[(k + 1) % 3], p[k]) for k in range(3)]       # corner k to corner k + 1
    length = [np.sqrt(dot3(s, s)) for s in side]
    normal = _cross(side[0], _minus(p[2], p[0]))                  # the same at every corner
    # A corner's cross product is off by a few eps of its two edges' product: bound that by
    # the face's two longest edges, for all three corners.
    longest = np.maximum.reduce(length)
    margin = SIGN_MARGIN * longest * (sum(length) - longest - np.minimum.reduce(length)) \
        + _UNDERFLOW
    corner = F.T.ravel()                       # corner 0 of every face, then 1, then 2
    axis = [np.bincount(corner, np.tile(c, 3), minlength=n) for c in normal]
    size = np.maximum(np.sqrt(dot3(axis, axis)), _UNDERFLOW)
    axis = [(c / size)[corner] for c in axis]                     # each corner's vertex normal
    up = dot3(axis, [np.tile(c, 3) for c in normal])   # the projected corner's double area
    out = [np.concatenate([s[k] for s in side]) for k in range(3)]     # to the next corner
    back = [-np.concatenate([side[2][k], side[0][k], side[1][k]]) for k in range(3)]  # before
    along = dot3(out, back) - dot3(out, axis) * dot3(back, axis)
    ok = np.bincount(corner, up <= np.tile(margin, 3), minlength=n) == 0
    ok &= np.bincount(corner, np.arctan2(up, along), minlength=n) < 3.0 * np.pi
    ok &= np.bincount(corner, minlength=n) > 0
    # A whole link: sorted by vertex, the neighbours each corner leaves from and goes to agree.
    ahead, behind = F[:, [1, 2, 0]].T.ravel(), F[:, [2, 0, 1]].T.ravel()
    leave, enter = np.sort(corner * n + ahead), np.sort(corner * n + behind)
    ok[leave[leave != enter] // n] = False
    return ok


def _minus(a, b):
    return [a[k] - b[k] for k in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
