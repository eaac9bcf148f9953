"""How close two faces that share no vertex come: a float lower bound by separating axes, then
their distance where the bound does not settle it. What the crossing guard reads to keep sheets of
foil a float32-safe gap apart (``float32.clearance``; tests/core/test_float32.py)."""

from __future__ import annotations

import numpy as np

from .distance import point_triangle_sq
from .tritri import separated
from .vectors import dot as _dot

_NEXT = [1, 2, 0]
_PAIRS = 256     # triangle pairs a batch of distances


def segment_distances_sq(p1, q1, p2, q2) -> np.ndarray:
    """Squared distances between segments [p1, q1] and [p2, q2] (N, 3), batched (Ericson,
    Real-Time Collision Detection 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    a, e = np.maximum(a, 1e-300), np.maximum(e, 1e-300)
    denom = a * e - b * b
    s = np.where(denom > 0, np.clip((b * f - c * e) / np.maximum(denom, 1e-300), 0.0, 1.0), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = p1 + d1 * s[:, None] - p2 - d2 * t[:, None]
    return _dot(gap, gap)


def triangle_distances(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Distances between triangles P[i] and Q[i] (N, 3, 3) that do not intersect: the least of
    each corner to the other triangle and of each edge to each edge (float). The six corner
    queries and the nine edge pairs go in one batch each, of up to _PAIRS pairs: the crossing
    guard asks for a few dozen at a time, where fifteen batches cost their calls (40 pairs:
    0.23 against 1.06 ms), and larger batches outgrow the cache."""
    return np.concatenate([_triangle_distances(P[s:s + _PAIRS], Q[s:s + _PAIRS])
                           for s in range(0, len(P), _PAIRS)] or [np.zeros(0)])


def _triangle_distances(P, Q):
    n = len(P)
    corners = np.concatenate([P.transpose(1, 0, 2), Q.transpose(1, 0, 2)]).reshape(-1, 3)
    faces = [np.tile(T[:, k], (3, 1)) for T in (Q, P) for k in range(3)]
    faces = [np.concatenate(faces[k::3]) for k in range(3)]     # Q for P's corners, then P
    best = point_triangle_sq(corners, *faces).reshape(6, n).min(axis=0)
    i, j = np.repeat(np.arange(3), 3), np.tile(np.arange(3), 3)
    ends = [P[:, i], P[:, np.take(_NEXT, i)], Q[:, j], Q[:, np.take(_NEXT, j)]]
    ends = [e.transpose(1, 0, 2).reshape(-1, 3) for e in ends]
    edges = segment_distances_sq(*ends).reshape(9, n).min(axis=0)
    return np.sqrt(np.minimum(best, edges))


def clear_by(V: np.ndarray, F: np.ndarray, pairs: np.ndarray,
             gap: float) -> tuple[np.ndarray, np.ndarray]:
    """(k,) masks for face pairs: they share no vertex; and, of those, separating axes show them
    farther apart than ``gap`` (so neither crossing nor nearer than it)."""
    Fi, Fj = F[pairs[:, 0]], F[pairs[:, 1]]
    apart = ~(Fi[:, :, None] == Fj[:, None, :]).any(axis=(1, 2))
    clear = np.zeros(len(pairs), dtype=bool)
    k = np.flatnonzero(apart)
    clear[k] = separated(V[Fi[k]], V[Fj[k]], gap)
    return apart, clear


def pair_gaps(V: np.ndarray, F: np.ndarray, pairs: np.ndarray, gap: float) -> np.ndarray:
    """(k,) for face pairs that share no vertex, their distance where it may be below ``gap``
    (inf where separating axes show it is not, and for pairs that share a vertex)."""
    out = np.full(len(pairs), np.inf)
    apart, clear = clear_by(V, F, pairs, gap)
    k = np.flatnonzero(apart & ~clear)
    if len(k):
        out[k] = triangle_distances(V[F[pairs[k, 0]]], V[F[pairs[k, 1]]])
    return out
