"""Signed depths of points under a closed foil: how far inside each is, from a few faces near it.

Inside or outside comes from the signed distance to the closest feature of the faces around the
point's nearest foil vertex, signed with that feature's angle-weighted pseudo-normal (Baerentzen
and Aanaes 2005), exact for a closed manifold mesh when the closest face is among those; where the
closest feature lies on the far rim of those faces, the search walks on. What the enclosure guard
(``containment``) reads. Tests: tests/core/test_containment.py.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..geometry.closest import (A, AB, AC, E, F, G, INV, FaceFrames, regions,
                                squared_distances)
from ..geometry.mesh import Topology, face_normals_areas
from ..geometry.vectors import cross, dot, norms

WALK_STEPS = 3      # moves of a point's candidate faces towards a closer rim feature
NARROW_FAN = 6      # a vertex with fewer faces (a split's midpoint) is searched with the faces
                    # across its fan's rim too


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(norms(v), 1e-300)[..., None]


def _vertex_pseudo_normals(x, faces, around, v):
    """Angle-weighted normals (u, 3) of vertices ``v`` (u,) from the faces around each."""
    valid = around[v] >= 0
    F = faces[np.where(valid, around[v], 0)]                    # (u, d, 3)
    k = np.argmax(F == v[:, None, None], axis=2)                # v's corner in each face
    a, b, c = (np.take_along_axis(F, ((k + s) % 3)[..., None], axis=2)[..., 0] for s in range(3))
    u, w = x[b] - x[a], x[c] - x[a]
    n = cross(u, w)
    angle = np.where(valid, np.arctan2(norms(n), dot(u, w)), 0.0)
    return (angle[..., None] * _unit(n)).sum(axis=1)


def feature_normals(x, topo, around, face_edges, edge_faces, f, feature, corners):
    """Pseudo-normals (q, 3) of the features points are closest to, and of no others: face ``f``
    (feature 0), its corner (1-3: angle-weighted over the faces around it) or its edge (4-6: the
    sum of the two faces' normals). ``corners`` = topo.faces[f]."""
    out = face_normals_areas(x, corners)[0]
    rows = np.flatnonzero((feature >= 1) & (feature <= 3))
    if len(rows):
        v, inverse = np.unique(corners[rows, feature[rows] - 1], return_inverse=True)
        out[rows] = _vertex_pseudo_normals(x, topo.faces, around, v)[inverse]
    rows = np.flatnonzero(feature >= 4)
    if len(rows):
        pair = topo.faces[edge_faces[face_edges[f[rows], feature[rows] - 4]]]   # (r, 2, 3)
        out[rows] = face_normals_areas(x, pair.reshape(-1, 3))[0].reshape(-1, 2, 3).sum(axis=1)
    return out


def _edge_has(corners, feature, v):
    """Whether the edge feature (4/5/6: ab/bc/ca) of each face has vertex ``v``."""
    k = np.clip(feature - 4, 0, 2)
    rows = np.arange(len(corners))
    return (corners[rows, k] == v) | (corners[rows, (k + 1) % 3] == v)


class Depths(NamedTuple):
    depth: np.ndarray      # (q,) signed distance to the foil, positive inside
    face: np.ndarray       # (q,) the closest face


def _closest_around(frames, around, points, nearest):
    """Closest point, feature code and face among the faces around each point's ``nearest``.

    The squared distance to every candidate comes from dot products alone; the feature and the
    closest point are built for the chosen face only."""
    cand = around[nearest]                                           # (q, d), -1 padded
    valid = cand >= 0
    faces = np.where(valid, cand, 0)
    rows, _, d1, d2, pp = frames.around(points, faces)
    sq = squared_distances(pp, d1, d2, rows[E], rows[F], rows[G], rows[INV])
    sq[~valid | np.isnan(sq)] = np.inf
    pick = np.argmin(sq, axis=1)
    q = np.arange(len(cand))
    face = faces[q, pick]
    chosen = frames.rows[:, face]
    feature, wb, wc = regions(d1[q, pick], d2[q, pick], chosen[E], chosen[F], chosen[G])
    closest = (chosen[A] + wb * chosen[AB] + wc * chosen[AC]).T
    return closest, feature, face


def wide_fans(topo: Topology, around: np.ndarray, face_edges: np.ndarray,
              edge_faces: np.ndarray) -> np.ndarray:
    """(n, d) candidate faces of each vertex for ``signed_depths``: its fan, -1 padded, and for a
    vertex with fewer than NARROW_FAN faces also the face across each rim edge of its fan.

    A narrow fan (the midpoint of a split edge has four faces) covers little around its vertex,
    and a point whose nearest vertex it is can be closest to a face just beyond it while the fan's
    closest feature lies inside one of its faces, where no walk starts: a 2k Suzanne, a noisy 2k
    bunny and a sparse hostile cloud each let a point out that way once edges were split."""
    narrow = np.flatnonzero(topo.degree < NARROW_FAN)
    width = max(around.shape[1], 2 * (NARROW_FAN - 1))
    table = np.full((len(around), width), -1, dtype=np.int64)
    table[:, :around.shape[1]] = around
    if len(narrow) == 0:
        return table
    fan = around[narrow]
    valid = fan >= 0
    f = np.where(valid, fan, 0)
    corner = np.argmax(topo.faces[f] == narrow[:, None, None], axis=2)
    rim = np.take_along_axis(face_edges[f], ((corner + 1) % 3)[..., None], axis=2)[..., 0]
    pair = edge_faces[rim]
    across = np.where(valid, np.where(pair[..., 0] == f, pair[..., 1], pair[..., 0]), -1)
    rows = np.concatenate([fan, across], axis=1)
    rows = np.take_along_axis(rows, np.argsort(rows < 0, axis=1, kind="stable"), axis=1)
    table[narrow, :min(width, rows.shape[1])] = rows[:, :width]
    return table


def signed_depths(x, topo, around, face_edges, edge_faces, points, nearest,
                  candidates=None, frames=None, table_row=None) -> Depths:
    """Signed distances of ``points`` to the foil, and the face each is closest to.

    ``nearest`` is each point's nearest foil vertex: the faces around it (``candidates``, by
    default ``around``; ``wide_fans`` for the guard) are the candidates. Where
    the closest feature found is on the far rim of those faces (a corner or edge away from the
    vertex), a face beyond it may be closer, and the sign could be wrong: the search moves on to
    the faces around that feature's corner nearest to the point (WALK_STEPS times at most).
    ``face_edges`` and ``edge_faces`` are ``mesh.face_edge_index`` and ``mesh.edge_face_pairs``;
    ``frames``: ``FaceFrames(x, topo.faces)``, if the caller has it. ``table_row``: with a
    ``candidates`` table of several blocks of n rows, each point's offset into it (its block),
    so that points searched over different tables share one pass.
    """
    frames = FaceFrames(x, topo.faces) if frames is None else frames
    candidates = around if candidates is None else candidates
    offset = 0 if table_row is None else table_row
    closest, feat, f = _closest_around(frames, candidates, points, nearest + offset)
    at = np.array(nearest, dtype=np.int64, copy=True)
    for _ in range(WALK_STEPS):
        corners = topo.faces[f]
        at_corner = corners[np.arange(len(f)), np.clip(feat - 1, 0, 2)] == at
        touches = np.where(feat == 0, True,
                           np.where(feat <= 3, at_corner, _edge_has(corners, feat, at)))
        rim = np.flatnonzero(~touches)
        if len(rim) == 0:
            break
        gaps = norms(x[corners[rim]] - points[rim, None, :])
        at[rim] = corners[rim, np.argmin(gaps, axis=1)]
        closest[rim], feat[rim], f[rim] = _closest_around(
            frames, candidates, points[rim], at[rim] + (0 if table_row is None else offset[rim]))
    normal = feature_normals(x, topo, around, face_edges, edge_faces, f, feat, topo.faces[f])
    gap = points - closest
    d = norms(gap)
    sign = np.where(dot(gap, normal) > 0, -1.0, 1.0)
    return Depths(sign * d, f)
