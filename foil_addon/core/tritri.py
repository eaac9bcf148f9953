"""Exact triangle-triangle and segment-triangle tests on batches, from orientation determinants.

Two closed triangles meet iff an edge of one meets the other (the ends of their intersection lie on
edges). An edge meets a triangle it is not coplanar with iff its ends are not strictly on one side
of the plane and the three Pluecker orientations against the triangle's edges agree in sign
(zeros included, so touching counts). Coplanar cases go to a 2D separating-axis test. Only signs
of orientation determinants are used (``exact.orient``: float64 with exact integer arithmetic where
round-off could flip the sign): no tolerances, no divisions.
"""

from __future__ import annotations

import numpy as np

from .exact import orient

_NEXT = [1, 2, 0]
_DROP = np.array([[1, 2], [0, 2], [0, 1]])


def plane_values(tri: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """(N, k) signed plane offsets (times twice the area) of pts (N, k, 3) w.r.t. tri (N, 3, 3)."""
    return orient(tri[:, None, 0], tri[:, None, 1], tri[:, None, 2], pts)


def _strictly_one_side(d: np.ndarray) -> np.ndarray:
    return (d > 0).all(axis=-1) | (d < 0).all(axis=-1)


def _same_sign(s: np.ndarray) -> np.ndarray:
    return (s >= 0).all(axis=-1) | (s <= 0).all(axis=-1)


def coplanar_segment_triangle(a, b, tri) -> np.ndarray:
    """Closed segment [a, b] (N, 3) vs triangle tri (N, 3, 3) lying in the same plane.

    Projects on the coordinate plane most parallel to the triangle and looks for a separating axis
    among the triangle's edge normals and the segment's normal.
    """
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    keep = _DROP[np.argmax(np.abs(n), axis=1)]  # (N, 2)
    t2 = np.take_along_axis(tri, keep[:, None, :], axis=2)  # (N, 3, 2)
    s2 = np.take_along_axis(np.stack([a, b], axis=1), keep[:, None, :], axis=2)  # (N, 2, 2)
    edges = np.concatenate([t2[:, _NEXT] - t2, (s2[:, 1] - s2[:, 0])[:, None]], axis=1)
    axes = np.stack([-edges[..., 1], edges[..., 0]], axis=-1)  # (N, 4, 2)
    pt = np.einsum("nac,nkc->nak", axes, t2)
    ps = np.einsum("nac,nkc->nak", axes, s2)
    separated = (ps.max(-1) < pt.min(-1)) | (pt.max(-1) < ps.min(-1))
    return ~separated.any(axis=1)


def segment_triangle(a, b, tri) -> np.ndarray:
    """Closed segment [a, b] (N, 3) meets closed triangle tri (N, 3, 3)?"""
    d = plane_values(tri, np.stack([a, b], axis=1))
    hit = np.zeros(len(a), dtype=bool)
    cand = np.flatnonzero(~_strictly_one_side(d))
    if len(cand) == 0:
        return hit
    dc = d[cand]
    coplanar = (dc == 0).all(axis=1)
    ac, bc, tc = a[cand], b[cand], tri[cand]
    s = orient(ac[:, None], bc[:, None], tc, tc[:, _NEXT])
    hit[cand] = ~coplanar & _same_sign(s)
    if coplanar.any():
        k = cand[coplanar]
        hit[k] = coplanar_segment_triangle(a[k], b[k], tri[k])
    return hit


def triangles_intersect(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Closed triangles P[i] (N, 3, 3) and Q[i] meet anywhere (touching included)?"""
    dQ = plane_values(P, Q)  # Q's vertices against P's plane
    dP = plane_values(Q, P)
    out = np.zeros(len(P), dtype=bool)
    cand = np.flatnonzero(~(_strictly_one_side(dQ) | _strictly_one_side(dP)))
    if len(cand) == 0:
        return out
    P, Q, dP, dQ = P[cand], Q[cand], dP[cand], dQ[cand]
    # O[n, i, j] = orient(P_i, P_i+1, Q_j, Q_j+1); it is also orient(Q_j, Q_j+1, P_i, P_i+1).
    O = orient(P[:, :, None], P[:, _NEXT][:, :, None], Q[:, None, :], Q[:, None, _NEXT])
    eP = np.stack([dP, dP[:, _NEXT]], axis=-1)  # (N, 3 edges, 2 ends)
    eQ = np.stack([dQ, dQ[:, _NEXT]], axis=-1)
    copP = (eP == 0).all(-1)
    copQ = (eQ == 0).all(-1)
    hitP = ~_strictly_one_side(eP) & ~copP & _same_sign(O)
    hitQ = ~_strictly_one_side(eQ) & ~copQ & _same_sign(np.swapaxes(O, 1, 2))
    hit = hitP.any(1) | hitQ.any(1)
    # Edges lying in the other triangle's plane: 2D test, only where still undecided.
    for cop, A, T in ((copP, P, Q), (copQ, Q, P)):
        rows, edge = np.nonzero(cop & ~hit[:, None])
        if len(rows):
            met = coplanar_segment_triangle(A[rows, edge], A[rows, np.take(_NEXT, edge)], T[rows])
            hit[rows[met]] = True
    out[cand] = hit
    return out
