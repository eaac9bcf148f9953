"""Exact triangle-triangle and segment-triangle tests on batches, from orientation determinants.

Two closed triangles meet iff an edge of one meets the other (the ends of their intersection lie on
edges). An edge meets a triangle it is not coplanar with iff its ends are not strictly on one side
of the plane and the three Pluecker orientations against the triangle's edges agree in sign
(zeros included, so touching counts). Coplanar cases go to a 2D test on the orientations seen
along one coordinate axis. Only signs of orientation determinants are used (``exact.orient`` and
``exact.orient2``: float64 with exact integer arithmetic where round-off could flip the sign): no
tolerances, no divisions. Triangles must have a plane (corners not collinear). Before them, a float separating-axis
filter (``separated``) sets apart the pairs whose gap is far beyond round-off; it can only say
"apart" where the exact test would, so the verdicts are the same, at a fraction of the cost where
pairs lie nearly in one plane.
"""

from __future__ import annotations

import numpy as np

from .exact import orient, orient2
from .vectors import cross

_NEXT = [1, 2, 0]
# What the float gap between two projections may be off by, relative to the sum of the terms'
# magnitudes: each dot product of three terms by 3 eps of it, the two by 6 eps, and the
# subtraction's own rounding stays within the other 2 eps; products that underflow are off by
# less than the smallest normal number, which the bound adds.
_SEPARATION_ERROR = 8.0 * np.finfo(np.float64).eps
_UNDERFLOW = np.finfo(np.float64).tiny


def plane_values(tri: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """(N, k) signed plane offsets (times twice the area) of pts (N, k, 3) w.r.t. tri (N, 3, 3)."""
    return orient(tri[:, None, 0], tri[:, None, 1], tri[:, None, 2], pts)


def _strictly_one_side(d: np.ndarray) -> np.ndarray:
    return (d > 0).all(axis=-1) | (d < 0).all(axis=-1)


def _same_sign(s: np.ndarray) -> np.ndarray:
    return (s >= 0).all(axis=-1) | (s <= 0).all(axis=-1)


def projection_axis(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For triangles (N, 3, 3): a coordinate axis along which each keeps its area (the float
    normal's largest component, if not exactly 0), and that normal component (exact sign; 0 on
    every axis only for collinear corners). Projected along it, the triangle's plane keeps its
    shape's orientation, so 2D orientations there decide overlaps within the plane."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    axis = np.argmax(np.abs(cross(b - a, c - a)), axis=1)
    value = orient2(a, b, c, axis)
    zero = np.flatnonzero(value == 0)
    if len(zero):       # the largest float component is round-off: every axis, exactly
        n = np.stack([orient2(a[zero], b[zero], c[zero], k) for k in range(3)], axis=1)
        axis[zero] = np.argmax(np.abs(n), axis=1)
        value[zero] = np.take_along_axis(n, axis[zero, None], axis=1)[:, 0]
    return axis, value


def _sign(x: np.ndarray) -> np.ndarray:
    return np.sign(x).astype(np.int8)


def coplanar_segments_meet(p, q, r, s, axis) -> np.ndarray:
    """Closed segments [p, q] and [r, s] (N, 3) lying in one plane whose normal has a non-zero
    ``axis`` component (N,) meet? Exact: orientation signs, and for collinear segments the
    comparison of their boxes (on one line, segments meet iff their boxes do)."""
    o1, o2 = _sign(orient2(p, q, r, axis)), _sign(orient2(p, q, s, axis))
    o3, o4 = _sign(orient2(r, s, p, axis)), _sign(orient2(r, s, q, axis))
    collinear = (o1 == 0) & (o2 == 0) & (o3 == 0) & (o4 == 0)
    boxes = ((np.minimum(p, q) <= np.maximum(r, s)) & (np.minimum(r, s) <= np.maximum(p, q))).all(1)
    return np.where(collinear, boxes, (o1 * o2 <= 0) & (o3 * o4 <= 0))


def coplanar_segment_triangle(a, b, tri) -> np.ndarray:
    """Closed segment [a, b] (N, 3) vs closed triangle tri (N, 3, 3) lying in the same plane.

    Exact: an end of the segment lies in the triangle (its orientations against the three edges
    agree with the triangle's own), or the segment meets one of its edges. Seen along the axis
    where the triangle looks largest. A triangle with collinear corners (no plane) is reported as
    met: the callers skip such faces (``intersect.degenerate_by_sign``), and a guard errs safe.
    """
    axis, normal = projection_axis(tri)
    side = _sign(normal)
    hit = side == 0
    for p in (a, b):
        o = np.stack([_sign(orient2(tri[:, k], tri[:, _NEXT[k]], p, axis)) for k in range(3)], 1)
        hit |= (o * side[:, None] >= 0).all(axis=1)
    for k in range(3):
        rest = np.flatnonzero(~hit)
        if len(rest) == 0:
            break
        hit[rest] = coplanar_segments_meet(a[rest], b[rest], tri[rest, k],
                                           tri[rest, _NEXT[k]], axis[rest])
    return hit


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


def separated(P: np.ndarray, Q: np.ndarray, gap: float = 0.0) -> np.ndarray:
    """(N,) bool: float arithmetic alone shows triangles P[i] and Q[i] (N, 3, 3) to be apart
    (with ``gap``: farther apart than it, along one axis, so at least that far).

    An axis along which the two triangles' corners project to disjoint intervals separates
    them, whatever the axis' own round-off (it is some fixed vector): only the rounding of the
    projections must be covered, and a gap larger than its bound is. The axes tried are the two
    normals, then, for pairs they leave, the edge normals within each plane. Those settle pairs
    that lie nearly in one plane (pieces of one face of a coarse frame), whose orientation signs
    are round-off and would need exact arithmetic. False says nothing: the exact test decides.
    """
    eP, eQ = P[:, _NEXT] - P, Q[:, _NEXT] - Q
    normals = np.stack([cross(eP[:, 0], eP[:, 1]), cross(eQ[:, 0], eQ[:, 1])], axis=1)
    size = _largest(*np.abs(np.concatenate([P, Q], axis=1)).swapaxes(0, 1))          # (N, 3)
    apart = _apart_along(normals, P, Q, size, gap)
    rest = np.flatnonzero(~apart)
    if len(rest):
        nP, nQ = normals[rest, :1], normals[rest, 1:]
        in_planes = np.concatenate([cross(nP, eP[rest]), cross(nQ, eQ[rest])], axis=1)
        apart[rest] = _apart_along(in_planes, P[rest], Q[rest], size[rest], gap)
    return apart


def _apart_along(axes: np.ndarray, P: np.ndarray, Q: np.ndarray,
                 size: np.ndarray, gap: float = 0.0) -> np.ndarray:
    """(N,) whether one of ``axes`` (N, a, 3) parts P[i] from Q[i] by more than round-off (and
    ``gap`` times the axis' length); ``size`` (N, 3): the largest magnitude of each coordinate
    over the six corners."""
    bound = _SEPARATION_ERROR * np.einsum("nak,nk->na", np.abs(axes), size) + _UNDERFLOW
    if gap > 0:
        bound += gap * np.sqrt(np.einsum("nak,nak->na", axes, axes))
    on_p = [np.einsum("nak,nk->na", axes, P[:, c]) for c in range(3)]              # 3 x (N, a)
    on_q = [np.einsum("nak,nk->na", axes, Q[:, c]) for c in range(3)]
    gap = np.maximum(np.minimum(np.minimum(*on_q[:2]), on_q[2]) - _largest(*on_p),
                     np.minimum(np.minimum(*on_p[:2]), on_p[2]) - _largest(*on_q))
    return (gap > bound).any(axis=1)


def _largest(*arrays):
    """Element-wise maximum of a few arrays (faster than reducing a stack of them)."""
    out = np.maximum(arrays[0], arrays[1])
    for a in arrays[2:]:
        np.maximum(out, a, out=out)
    return out


def triangles_intersect(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Closed triangles P[i] (N, 3, 3) and Q[i] meet anywhere (touching included)?"""
    out = np.zeros(len(P), dtype=bool)
    rest = np.flatnonzero(~separated(P, Q))
    if len(rest):
        out[rest] = _triangles_intersect(P[rest], Q[rest])
    return out


def _triangles_intersect(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``triangles_intersect`` from the orientation signs alone."""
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
