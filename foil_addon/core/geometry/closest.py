"""The closest point on triangles to points, from dot products: the enclosure guard's and the
contacts' shared inner loop (Ericson, Real-Time Collision Detection, 5.1.5).

``FaceFrames`` precomputes each face's corner, edges and their dot products once per step, so that
every point testing that face gathers them in one go. Tests: tests/core/test_containment.py
(closest points and squared distances against an independent distance).
"""

from __future__ import annotations

import numpy as np

from .vectors import dot, dot3

def regions(d1, d2, e, f, g):
    """Feature codes and the barycentric weights of b and c of the closest points on triangles,
    from the dot products d1 = ab.ap, d2 = ac.ap and the triangles' e = ab.ab, f = ab.ac,
    g = ac.ac (Ericson's regions; the other four products follow from these). Any shape.

    Written with ``np.where`` rather than ``np.select`` (which costs ~40 NumPy calls each): the
    same values to the last bit in a third of the calls (tests/core/test_containment.py)."""
    d3, d4, d5, d6 = d1 - e, d2 - f, d1 - f, d2 - g
    vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
    conditions = [
        (d1 <= 0) & (d2 <= 0),
        (d3 >= 0) & (d4 <= d3),
        (d6 >= 0) & (d5 <= d6),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),
    ]
    feature = np.zeros(np.shape(d1), dtype=np.int64)
    for code in range(6, 0, -1):               # the first condition that holds decides
        feature[conditions[code - 1]] = code
    with np.errstate(divide="ignore", invalid="ignore"):
        t_ab = d1 / (d1 - d3)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        t_ca = d2 / (d2 - d6)
        denom = 1.0 / (va + vb + vc)
        v, w = vb * denom, vc * denom
    interior = feature == 0
    on_bc = feature == 5
    wb = np.where(interior, v, np.where(feature == 4, t_ab,
                                        np.where(on_bc, 1.0 - t_bc, (feature == 2) * 1.0)))
    wc = np.where(interior, w, np.where(on_bc, t_bc,
                                        np.where(feature == 6, t_ca, (feature == 3) * 1.0)))
    return feature, _finite(wb), _finite(wc)


def _finite(a):
    """``np.nan_to_num(a)``, with two calls where ``a`` is already finite (nearly always)."""
    return a if np.isfinite(a).all() else np.nan_to_num(a)


def closest_on_triangles(p, a, b, c):
    """Closest points on triangles (a, b, c) to p, all (k, 3), the feature each lies on, and its
    barycentric weights (k, 3).

    Feature codes: 0 face interior, 1/2/3 corner a/b/c, 4/5/6 edge ab/bc/ca (Ericson's regions).
    """
    ab, ac, ap = b - a, c - a, p - a
    feature, wb, wc = regions(dot(ab, ap), dot(ac, ap), dot(ab, ab), dot(ab, ac), dot(ac, ac))
    return a + wb[:, None] * ab + wc[:, None] * ac, feature, np.stack([1.0 - wb - wc, wb, wc], axis=1)


# Rows of FaceFrames.rows: corner a, edges ab and ac, e = ab.ab, f = ab.ac, g = ac.ac, 1 / (e g - f^2).
A, AB, AC, E, F, G, INV = slice(0, 3), slice(3, 6), slice(6, 9), 9, 10, 11, 12


class FaceFrames:
    """Each face's corner a, edges ab and ac, their dot products e = ab.ab, f = ab.ac, g = ac.ac
    and 1 / (e g - f^2), as the rows of one (13, m) array (A, AB, AC, E, F, G, INV above): computed
    once per call, shared by every point that has the face among its candidates, and fetched for
    all of them by one gather (a gather per quantity cost as much as the arithmetic)."""

    def __init__(self, x: np.ndarray, faces: np.ndarray):
        rows = np.empty((13, len(faces)))
        a = x[faces[:, 0]].T
        rows[A] = a
        np.subtract(x[faces[:, 1]].T, a, out=rows[AB])
        np.subtract(x[faces[:, 2]].T, a, out=rows[AC])
        ab, ac = rows[AB], rows[AC]
        rows[E], rows[F], rows[G] = dot3(ab, ab), dot3(ab, ac), dot3(ac, ac)
        with np.errstate(divide="ignore"):
            np.divide(1.0, rows[E] * rows[G] - rows[F] * rows[F], out=rows[INV])
        self.rows = rows

    def around(self, points: np.ndarray, faces: np.ndarray):
        """The rows of ``faces`` (q, d) gathered, (13, q, d), with ap (3, q, d) from each face's
        corner a to the point (q, 3) of its row, and d1 = ab.ap, d2 = ac.ap, pp = ap.ap (q, d)."""
        rows = np.take(self.rows, faces, axis=1)
        ap = points.T[:, :, None] - rows[A]
        return rows, ap, dot3(rows[AB], ap), dot3(rows[AC], ap), dot3(ap, ap)


def squared_distances(pp, d1, d2, e, f, g, inv):
    """Squared distances from points to triangles, from |ap|^2 = pp, d1 = ab.ap, d2 = ac.ap and
    the triangles' e = ab.ab, f = ab.ac, g = ac.ac and inv = 1 / (e g - f^2): to the plane where
    the projection falls inside the triangle, else to the nearest of the three edges (the same as
    Ericson's regions, with fewer passes over the data; in place where it can be, since this is
    the enclosure guard's inner loop). Any shape; NaN only for degenerate triangles."""
    with np.errstate(divide="ignore", invalid="ignore"):
        v = g * d1
        v -= f * d2
        v *= inv
        w = e * d2
        w -= f * d1
        w *= inv
        plane = v * d1
        plane += w * d2
        np.subtract(pp, plane, out=plane)
        inside = (v >= 0) & (w >= 0)
        v += w
        inside &= v <= 1.0
        h = d2 - d1                                          # bc.bp = d2 - d1 - f + e
        h -= f
        h += e
        bb = e + g                                           # bc.bc
        bb -= 2.0 * f
        bp = pp - 2.0 * d1                                   # bp.bp
        bp += e
        edge = np.full_like(pp, np.inf)
        for along, length, base in ((d1, e, pp), (d2, g, pp), (h, bb, bp)):
            t = along / length                               # the closest point's share of the edge
            np.clip(t, 0.0, 1.0, out=t)
            sq = 2.0 * along
            sq -= t * length
            sq *= t
            np.subtract(base, sq, out=sq)
            np.fmin(edge, sq, out=edge)
    return np.where(inside, plane, edge)
