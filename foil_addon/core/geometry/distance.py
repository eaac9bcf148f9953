"""Exact point-to-mesh distance, area-uniform surface sampling, Chamfer and Hausdorff distances.

Candidate faces come from k-d trees of face centroids, one per face-size class: a face whose
centroid is at distance D from the query is at least D - r away (r: its bounding radius), so a
query is settled once its best exact distance (over its k nearest centroids) is below the k-th
centroid distance minus the class's largest r; the others fetch every centroid within best + r,
a block of queries at a time. A candidate is tested exactly only if neither its centroid bound nor
the distance to its plane (a lower bound too) rules it out against the query's best so far, or
from the start against the distance to each class's nearest-centroid face (an upper bound): on a
convex hull, whose few large faces are all near a point deep inside, the plane bound rules out
nearly all of them.
"""

from __future__ import annotations

from itertools import chain
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from .vectors import cross, norms

_K0 = 8
_PAIRS = 1 << 19
_BLOCK = 4096  # queries per ball fetch: their candidate pairs stay a few million
_ROUNDING = 1e-12  # relative room for the rounding of a bound (thousands of times eps)


def _dot(u, v):
    return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]


def _segment_sq(p, a, b):
    ab = b - a
    t = np.clip(_dot(p - a, ab) / np.maximum(_dot(ab, ab), 1e-300), 0.0, 1.0)
    d = p - a - t[:, None] * ab
    return _dot(d, d)


def point_triangle_sq(p, a, b, c) -> np.ndarray:
    """Squared exact distance from p[i] to the closed triangle (a[i], b[i], c[i]), batched."""
    n = cross(b - a, c - a)
    nn = _dot(n, n)
    inside = ((_dot(cross(b - a, p - a), n) >= 0) & (_dot(cross(c - b, p - b), n) >= 0)
              & (_dot(cross(a - c, p - c), n) >= 0) & (nn > 0))
    edge = np.minimum(np.minimum(_segment_sq(p, a, b), _segment_sq(p, b, c)), _segment_sq(p, c, a))
    plane = _dot(p - a, n) ** 2 / np.maximum(nn, 1e-300)
    return np.where(inside, np.minimum(plane, edge), edge)


def _size_classes(r: np.ndarray) -> list[np.ndarray]:
    ref = np.median(r[r > 0]) if np.any(r > 0) else 1.0
    level = np.clip(np.floor(np.log(np.maximum(r, 1e-300) / ref) / np.log(4)), -1, 4)
    return [np.flatnonzero(level == lv) for lv in np.unique(level)]


def _planes(T):
    """Unit normals, plane offsets and 1 / sin of the angle at corner 0 of the triangles T (m, 3, 3).

    A degenerate face gets a zero normal: its plane bound is then 0 and never rules it out.
    """
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    normal = cross(e1, e2)
    length = norms(normal)
    spread = norms(e1) * norms(e2)
    normal = np.divide(normal, length[:, None], out=np.zeros_like(normal), where=length[:, None] > 0)
    tilt = np.divide(spread, length, out=np.zeros_like(length), where=length > 0)
    return normal, _dot(normal, T[:, 0]), tilt


def point_mesh_distance(V, F, Q, return_face: bool = False):
    """Exact unsigned distance (q,) from each query point to the triangle mesh (V, F).

    With ``return_face`` also the index of a nearest face (q,) int64.
    """
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    Q = np.asarray(Q, dtype=np.float64).reshape(-1, 3)
    if len(F) == 0:
        raise ValueError("point_mesh_distance: the mesh has no faces")
    T = V[F]
    cent = T.mean(axis=1)
    rad = norms(T - cent[:, None]).max(axis=1)
    normal, offset, tilt = _planes(T)
    scale = np.abs(T).max(axis=(1, 2)) + rad  # the size of the face's coordinates, for rounding
    best, bound = np.full(len(Q), np.inf), np.full(len(Q), np.inf)
    face = np.full(len(Q), -1, dtype=np.int64)

    def settle(rows, cand):
        """Exact distances of the (rows[i], cand[i]) pairs; keep each query's best.

        A pair is skipped when a bound shows that it cannot beat the query's best so far (or its
        upper bound): neither |q - centroid| - radius nor the distance to the face's plane (each
        with a margin for its rounding) may exceed it.
        """
        q = Q[rows]
        limit = (np.minimum(best[rows], bound[rows]) * (1 + 1e-9)
                 + _ROUNDING * (np.abs(q).max(axis=1) + scale[cand]))
        gap = q - cent[cand]
        keep = np.sqrt(_dot(gap, gap)) - rad[cand] <= limit
        rows, cand, q, limit = rows[keep], cand[keep], q[keep], limit[keep]
        # A thin face's normal is off by about eps / sin(its angle at corner 0), which tilts its
        # plane by that much over the query's lateral distance (at most limit + 2 r).
        slack = _ROUNDING * tilt[cand] * (limit + 2.0 * rad[cand])
        keep = np.abs(_dot(q, normal[cand]) - offset[cand]) <= limit + slack
        rows, cand, q = rows[keep], cand[keep], q[keep]
        for s in range(0, len(rows), _PAIRS):
            r, c = rows[s:s + _PAIRS], cand[s:s + _PAIRS]
            d = np.sqrt(point_triangle_sq(q[s:s + _PAIRS], T[c, 0], T[c, 1], T[c, 2]))
            o = np.lexsort((d, r))  # per query, the smallest first
            first = o[np.r_[True, r[o][1:] != r[o][:-1]]]
            better = d[first] < best[r[first]]
            best[r[first][better]] = d[first][better]
            face[r[first][better]] = c[first][better]

    # First the k nearest centroids of every size class, so that each query has its best over all
    # classes before any class fetches the centroids within best + r_max: a point far from a mesh
    # of mixed sizes (deep inside a convex hull) would otherwise fetch the faces of the small
    # classes with the loose bound those alone give. Before that, the face of each class's nearest
    # centroid bounds the distance from above, so faces that cannot come within it are skipped
    # from the start (the bound is not a result: the face found is the same, ties included).
    nearest = []
    for members in _size_classes(rad):
        tree, r_max = cKDTree(cent[members]), rad[members].max()
        k = min(_K0, len(members))
        dc, ic = tree.query(Q, k=k)
        dc, ic = dc.reshape(len(Q), k), members[ic.reshape(len(Q), k)]
        probe = ic[:, 0]
        bound = np.minimum(bound, np.sqrt(point_triangle_sq(Q, T[probe, 0], T[probe, 1],
                                                            T[probe, 2])))
        nearest.append((members, tree, r_max, dc[:, -1], ic))
    classes = []
    for members, tree, r_max, kth, ic in nearest:
        settle(np.repeat(np.arange(len(Q)), ic.shape[1]), ic.reshape(-1))
        if ic.shape[1] < len(members):
            classes.append((members, tree, r_max, kth))
    for members, tree, r_max, kth in classes:
        # Faces beyond the k-th centroid are at least kth - r_max away: if that cannot beat the
        # best, the query is settled; otherwise fetch every centroid within best + r_max.
        todo = np.flatnonzero(best > kth - r_max)
        for block in np.array_split(todo, max(1, -(-len(todo) // _BLOCK))):
            hits = tree.query_ball_point(Q[block], best[block] + r_max)
            counts = np.fromiter(map(len, hits), dtype=np.int64, count=len(hits))
            rows = np.repeat(block, counts)
            cand = members[np.fromiter(chain.from_iterable(hits), np.int64, len(rows))]
            settle(rows, cand)
    return (best, face) if return_face else best


def face_areas(V, F) -> np.ndarray:
    T = np.asarray(V, dtype=np.float64)[np.asarray(F, dtype=np.int64).reshape(-1, 3)]
    return 0.5 * norms(cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]))


def sample_surface(V, F, n: int, rng=None) -> np.ndarray:
    """n points (n, 3) uniformly distributed by area on the mesh; rng: Generator or seed."""
    rng = np.random.default_rng(rng)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    cum = np.cumsum(face_areas(V, F))
    if len(cum) == 0 or not cum[-1] > 0:
        raise ValueError("sample_surface: the mesh has no area to sample")
    f = np.minimum(np.searchsorted(cum, rng.random(n) * cum[-1], side="right"), len(F) - 1)
    s, t = np.sqrt(rng.random(n)), rng.random(n)
    T = V[F[f]]
    return ((1 - s)[:, None] * T[:, 0] + (s * (1 - t))[:, None] * T[:, 1]
            + (s * t)[:, None] * T[:, 2])


class SurfaceDistance(NamedTuple):
    chamfer: float
    """Mean of the two mean sample-to-surface distances."""
    hausdorff: float
    """Largest sample-to-surface distance either way (a sampled lower bound of the true one)."""


def chamfer_hausdorff(V1, F1, V2, F2, n: int = 20_000, seed: int = 0) -> SurfaceDistance:
    """Symmetric Chamfer and Hausdorff distances between two meshes from n samples of each."""
    rng = np.random.default_rng(seed)
    d12 = point_mesh_distance(V2, F2, sample_surface(V1, F1, n, rng))
    d21 = point_mesh_distance(V1, F1, sample_surface(V2, F2, n, rng))
    return SurfaceDistance(float((d12.mean() + d21.mean()) / 2), float(max(d12.max(), d21.max())))
