"""Closed, outward-oriented reference meshes: the true surfaces behind the test clouds."""

from __future__ import annotations

import numpy as np

from foil_addon.core.geometry.topology import unique_edges
from foil_addon.core.geometry.vectors import cross


def signed_volume(V, F) -> float:
    """Enclosed volume, positive for outward-oriented closed meshes."""
    T = np.asarray(V, dtype=np.float64)[np.asarray(F)]
    return float(np.einsum("ij,ij->", T[:, 0], cross(T[:, 1], T[:, 2])) / 6.0)


def _outward(V, F):
    return (V, F[:, ::-1].copy()) if signed_volume(V, F) < 0 else (V, F)


def icosphere(subdivisions: int = 3, radius: float = 1.0):
    """Geodesic sphere: 20 * 4**subdivisions faces, vertices exactly on the sphere."""
    t = (1 + 5 ** 0.5) / 2
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
                 dtype=np.float64)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    for _ in range(subdivisions):
        edges, edge_of, _ = unique_edges(F)
        mid = (V[edges[:, 0]] + V[edges[:, 1]]) / 2
        e = edge_of.reshape(-1, 3) + len(V)  # midpoints of edges (0,1), (1,2), (2,0)
        V = np.vstack([V, mid])
        F = np.concatenate([np.stack([F[:, 0], e[:, 0], e[:, 2]], 1),
                            np.stack([F[:, 1], e[:, 1], e[:, 0]], 1),
                            np.stack([F[:, 2], e[:, 2], e[:, 1]], 1), e])
    V = radius * V / np.linalg.norm(V, axis=1, keepdims=True)
    return _outward(V, F)


def torus_mesh(major: float = 1.0, minor: float = 0.35, n_major: int = 96, n_minor: int = 36):
    """Parametric torus around z, vertices on the surface, genus 1."""
    u = np.arange(n_major) * 2 * np.pi / n_major
    v = np.arange(n_minor) * 2 * np.pi / n_minor
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = major + minor * np.cos(vv)
    V = np.stack([ring * np.cos(uu), ring * np.sin(uu), minor * np.sin(vv)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    d = i * n_minor + (j + 1) % n_minor
    F = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                        np.stack([a, c, d], -1).reshape(-1, 3)])
    return _outward(V, F)


def prism_mesh(polygon, height: float = 1.0, centre=None):
    """Extrude a counter-clockwise simple polygon (k, 2) along z, centred on z = 0.

    Caps are fans from ``centre``, which must see every edge (a point of the polygon's kernel).
    """
    P = np.asarray(polygon, dtype=np.float64)
    k = len(P)
    c = P.mean(axis=0) if centre is None else np.asarray(centre, dtype=np.float64)
    z = height / 2
    V = np.vstack([np.c_[P, np.full(k, -z)], np.c_[P, np.full(k, z)], [[*c, -z], [*c, z]]])
    i = np.arange(k)
    n = (i + 1) % k
    bottom, top = 2 * k, 2 * k + 1
    F = np.concatenate([
        np.stack([np.full(k, bottom), n, i], 1),
        np.stack([np.full(k, top), i + k, n + k], 1),
        np.stack([i, n, n + k], 1),
        np.stack([i, n + k, i + k], 1),
    ]).astype(np.int64)
    return _outward(V, F)


def l_polygon(size: float = 1.0) -> np.ndarray:
    """L-shaped outline: a 2x2 square (times ``size``) minus its upper-right quarter, centred."""
    P = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=np.float64) - 0.75
    return P * size


def star_polygon(points: int = 5, outer: float = 1.0, inner: float = 0.5) -> np.ndarray:
    """Star outline alternating outer and inner radii, counter-clockwise."""
    angle = np.pi / 2 + np.arange(2 * points) * np.pi / points
    r = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return np.stack([r * np.cos(angle), r * np.sin(angle)], axis=1)


def dented_box(half_width: float = 1.0, dent: float = 0.85):
    """Box whose four side faces are pyramids pushed in to ``dent`` * half_width from the centre.

    Vertices are the 8 corners then the 4 dent apexes (+x, -x, +y, -y), as in ``paper_box``.
    """
    h = float(half_width)
    corners = np.array([[x, y, z] for z in (-h, h) for y in (-h, h) for x in (-h, h)])
    apex = dent * h * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=np.float64)
    V = np.vstack([corners, apex])
    faces = []
    # Each box face: normal axis, sign, and the dent apex index (None for top and bottom).
    for axis, sign, apex_index in ((0, 1, 8), (0, -1, 9), (1, 1, 10), (1, -1, 11),
                                   (2, 1, None), (2, -1, None)):
        ring = np.flatnonzero(corners[:, axis] == sign * h)
        t1, t2 = (axis + 1) % 3, (axis + 2) % 3
        ang = np.arctan2(sign * corners[ring, t2], corners[ring, t1])
        ring = ring[np.argsort(ang)]  # counter-clockwise seen from outside
        if apex_index is None:
            faces += [[ring[0], ring[1], ring[2]], [ring[0], ring[2], ring[3]]]
        else:
            faces += [[apex_index, ring[q], ring[(q + 1) % 4]] for q in range(4)]
    return _outward(V, np.array(faces, dtype=np.int64))


def together(*meshes):
    """Several (V, F) meshes as one, the faces renumbered: a mesh of several pieces."""
    Vs, Fs, offset = [], [], 0
    for V, F in meshes:
        Vs.append(V)
        Fs.append(np.asarray(F) + offset)
        offset += len(V)
    return np.concatenate(Vs), np.concatenate(Fs)
