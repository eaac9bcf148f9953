"""Generalised winding numbers: exact (Van Oosterom-Strackee) and a fast tree hybrid.

w(q) = sum over faces of the signed solid angle the face subtends at q, over 4 pi: 1 inside and 0
outside a closed outward mesh, a smooth inside-ness for open or messy ones. The exact sum costs
q * m solid angles, too many for 20k queries on 40k faces, so ``winding_numbers`` puts the faces in
a k-d tree and, descending it (Barnes-Hut), replaces each cell far from a query (distance > beta *
radius) by its multipole expansion to third order (Barill et al. 2018); near leaves are exact.
"""

from __future__ import annotations

from itertools import product

import numpy as np
from .vectors import cross, norms

_PAIRS = 1 << 17  # (query, face) pairs evaluated at once: small enough to stay in cache
_EXACT_BELOW = 1 << 22  # below this many pairs the exact sum is cheap enough
_QUERIES = 2048  # queries descending the tree together
_SYM2 = [(i, j) for i in range(3) for j in range(i, 3)]
_SYM3 = [(i, j, k) for i in range(3) for j in range(i, 3) for k in range(j, 3)]
# Fold full tensors onto the symmetric monomials r_i r_j (6) and r_i r_j r_k (10).
_FOLD2 = np.array([[tuple(sorted(t)) == s for s in _SYM2] for t in product(range(3), repeat=2)],
                  dtype=np.float64)
_FOLD3 = np.array([[tuple(sorted(t)) == s for s in _SYM3] for t in product(range(3), repeat=3)],
                  dtype=np.float64)


def _solid_angles(ax, ay, az, bx, by, bz, cx, cy, cz) -> np.ndarray:
    """Signed solid angles of triangles (a, b, c) given relative to the query, per component."""
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc
           + (bx * cx + by * cy + bz * cz) * la + (cx * ax + cy * ay + cz * az) * lb)
    return 2.0 * np.arctan2(det, den)


def _prepare(V, F, Q):
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    Q = np.asarray(Q, dtype=np.float64).reshape(-1, 3)
    shift = V.mean(axis=0) if len(V) else np.zeros(3)  # centre to limit cancellation
    return V - shift, F, Q - shift


def winding_numbers_exact(V, F, Q) -> np.ndarray:
    """Exact generalised winding number of each query point (q,), in bounded-memory chunks."""
    V, F, Q = _prepare(V, F, Q)
    out = np.zeros(len(Q))
    if len(F) == 0 or len(Q) == 0:
        return out
    T = V[F].transpose(1, 2, 0).reshape(9, -1)  # T[3 * corner + axis, face], contiguous rows
    fc = min(len(F), _PAIRS)
    qc = max(1, _PAIRS // fc)
    for f0 in range(0, len(F), fc):
        t = T[:, None, f0:f0 + fc]
        for q0 in range(0, len(Q), qc):
            q = Q[q0:q0 + qc, :, None]
            rel = [t[3 * c + k] - q[:, k] for c in range(3) for k in range(3)]
            out[q0:q0 + qc] += _solid_angles(*rel).sum(axis=1)
    return out / (4 * np.pi)


def kd_levels(points: np.ndarray, leaf: int):
    """k-d ordering of points by median splits: (order, starts per level, coarsest first).

    Every level's cells are contiguous runs of ``order``; the last level's hold <= leaf points.
    """
    m = len(points)
    order = np.arange(m)
    levels = [np.array([0])]
    while True:
        starts = levels[-1]
        sizes = np.diff(np.append(starts, m))
        if sizes.max() <= leaf:
            return order, levels
        c = points[order]
        extent = np.maximum.reduceat(c, starts) - np.minimum.reduceat(c, starts)
        seg = np.repeat(np.arange(len(starts)), sizes)
        key = c[np.arange(m), np.argmax(extent, axis=1)[seg]]
        order = order[np.lexsort((key, seg))]
        levels.append(np.unique(np.concatenate([starts, (starts + sizes // 2)[sizes > leaf]])))


class _Nodes:
    """One tree level: per cell its centre, radius and multipole moments about the centre."""

    def __init__(self, T, cent, N, area, starts):
        sizes = np.diff(np.append(starts, len(T)))
        n_c = len(starts)
        seg = np.repeat(np.arange(n_c), sizes)
        wsum = np.add.reduceat(area, starts)
        plain = np.add.reduceat(cent, starts) / sizes[:, None]
        csum = np.add.reduceat(cent * area[:, None], starts) / np.maximum(wsum, 1e-300)[:, None]
        self.starts, self.sizes = starts, sizes
        self.centre = np.where(wsum[:, None] > 0, csum, plain)
        d = cent - self.centre[seg]
        self.radius = np.maximum.reduceat(
            norms(T - self.centre[seg][:, None]).max(axis=1), starts)
        # First moment M_ij = sum N_i d_j; second S_ijk = sum N_i (d_j d_k + face covariance).
        M = np.add.reduceat(N[:, :, None] * d[:, None, :], starts)
        e = T - cent[:, None, :]
        second = d[:, :, None] * d[:, None, :] + np.einsum("fvj,fvk->fjk", e, e) / 12.0
        S = np.add.reduceat(N[:, :, None, None] * second[:, None], starts)
        # Coefficients of 1, r, r_i r_j, r_i r_j r_k in the expansion, one row per cell.
        self.coef = np.concatenate([
            np.add.reduceat(N, starts), np.trace(M, axis1=1, axis2=2)[:, None],
            M.reshape(n_c, 9) @ _FOLD2,
            np.einsum("ciik->ck", S) * 2 + np.einsum("cijj->ci", S),
            S.reshape(n_c, 27) @ _FOLD3], axis=1)

    def far_field(self, q: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """Expanded solid angle of cell cells[k] seen from q[k] (k,)."""
        c = self.coef[cells]
        r = self.centre[cells] - q  # query -> cell centre
        x, y, z = r[:, 0], r[:, 1], r[:, 2]
        inv2 = 1.0 / np.maximum(x * x + y * y + z * z, 1e-300)
        mono2 = [r[:, i] * r[:, j] for i, j in _SYM2]
        rMr = sum(m * c[:, 4 + n] for n, m in enumerate(mono2))
        sr3 = sum(mono2[_SYM2.index((i, j))] * r[:, k] * c[:, 13 + n]
                  for n, (i, j, k) in enumerate(_SYM3))
        dip = x * c[:, 0] + y * c[:, 1] + z * c[:, 2]
        abr = x * c[:, 10] + y * c[:, 11] + z * c[:, 12]
        return np.sqrt(inv2) * inv2 * (dip + c[:, 3] - (3 * rMr + 1.5 * abr) * inv2
                                       + 7.5 * sr3 * inv2 * inv2)


class _Tree:
    """Faces in a k-d tree with branching 8; leaves padded to equal size for exact evaluation."""

    def __init__(self, V, F, leaf):
        T = V[F]
        cent = T.mean(axis=1)
        order, levels = kd_levels(cent, leaf)
        T, cent = T[order], cent[order]
        N = 0.5 * cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])  # vector area
        area = norms(N)
        levels = levels[::-3][::-1]  # every third binary level, keeping the finest
        self.levels = [_Nodes(T, cent, N, area, s) for s in levels]
        self.children = [np.searchsorted(fine, coarse)
                         for coarse, fine in zip(levels[:-1], levels[1:])]
        leaves = self.levels[-1]
        width = int(leaves.sizes.max())
        seg = np.repeat(np.arange(len(leaves.starts)), leaves.sizes)
        slot = np.arange(len(F)) - leaves.starts[seg]
        # Padding faces collapse onto the cell centre: zero area, zero solid angle.
        pad = np.repeat(leaves.centre[:, None, None, :], width, axis=1).repeat(3, axis=2)
        pad[seg, slot] = T
        self.table = np.ascontiguousarray(pad.transpose(2, 3, 0, 1).reshape(9, -1, width))

    def near_field(self, q: np.ndarray, rows: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """Exact solid angles of the faces of leaf cells[k] at q[rows[k]], summed per query."""
        out = np.zeros(len(q))
        step = max(1, _PAIRS // self.table.shape[2])
        for s in range(0, len(rows), step):
            r, c = rows[s:s + step], cells[s:s + step]
            qq = q[r]
            rel = [self.table[3 * v + k][c] - qq[:, k, None] for v in range(3) for k in range(3)]
            out += np.bincount(r, _solid_angles(*rel).sum(axis=1), minlength=len(q))
        return out

    def evaluate(self, q: np.ndarray, beta: float) -> np.ndarray:
        """Barnes-Hut descent: far cells are expanded, near ones opened, near leaves summed."""
        out = np.zeros(len(q))
        n_top = len(self.levels[0].starts)
        rows = np.repeat(np.arange(len(q)), n_top)
        cells = np.tile(np.arange(n_top), len(q))
        for depth, nodes in enumerate(self.levels):
            gap = norms(nodes.centre[cells] - q[rows])
            far = gap > beta * nodes.radius[cells]
            out += np.bincount(rows[far], nodes.far_field(q[rows[far]], cells[far]),
                               minlength=len(q))
            rows, cells = rows[~far], cells[~far]
            if depth == len(self.levels) - 1:
                return out + self.near_field(q, rows, cells)
            first = self.children[depth]
            count = np.diff(np.append(first, len(self.levels[depth + 1].starts)))[cells]
            start = np.cumsum(count) - count
            rows = np.repeat(rows, count)
            cells = np.repeat(first[cells] - start, count) + np.arange(len(rows))
        return out


def winding_numbers(V, F, Q, beta: float = 2.5, exact: bool | None = None,
                    leaf: int = 64) -> np.ndarray:
    """Generalised winding numbers (q,). ``exact=None`` picks the exact sum for small problems.

    The hybrid is exact near the surface; far clusters (distance > beta * radius) are expanded,
    with errors of order 1e-3 at the default, far below the 0.5 inside/outside threshold.
    """
    V, F, Q = _prepare(V, F, Q)
    if exact is None:
        exact = len(F) * len(Q) <= _EXACT_BELOW
    if exact or len(F) < 64:
        return winding_numbers_exact(V, F, Q)
    tree = _Tree(V, F, leaf)
    out = np.zeros(len(Q))
    for q0 in range(0, len(Q), _QUERIES):
        out[q0:q0 + _QUERIES] = tree.evaluate(Q[q0:q0 + _QUERIES], beta)
    return out / (4 * np.pi)
