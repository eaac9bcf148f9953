"""Keep the foil's sheets from passing through each other, step by step.

Self-collision pushes facing sheets apart, but where the foil crumples (a fin of two sheets pressed
together in a concave corner, a web under an ear) they still cross between vertices. The exact
test every few steps caught that only after the fact, and each retreat that followed halved the
pressure for the rest of the level: rounder fillets and slower runs. So every step tests, exactly,
the faces where the foil comes close to itself (around vertices nearer than a mean edge that share
no edge, found once per step), and the corners of faces that cross are put back to where they
were, as the fold guard does. The periodic full test stays as the safety net.

With a ``gap`` (``geometry.float32.clearance``: a few float32 steps at the cloud's magnitude) the
guard also puts back faces that share no vertex and came nearer than it in this step: crossings
that rounding to float32 would make stay out of the foil Blender holds. A pair already nearer
is let be as long as it does not come closer (else it could never part again).
"""

from __future__ import annotations

import numpy as np

from ..geometry import parallel
from ..geometry.clearance import clear_by, triangle_distances
from ..geometry.intersect import pairs_intersect
from ..geometry.mesh import Topology

CLOSE_EDGES = 1.0   # vertices nearer than this many mean edges, not sharing an edge, are close
ROUNDS = 3


def close_face_pairs(x: np.ndarray, topo: Topology, around: np.ndarray, radius: float,
                     x_old: np.ndarray | None = None, gap: float = 0.0) -> np.ndarray:
    """(k, 2) pairs of faces, one around each vertex of a pair nearer than ``radius`` that shares
    no edge: the only places where a step can make sheets cross (deduplicated, boxes overlapping;
    with ``x_old`` the boxes swept from there to ``x``, which hold any mix of the two that
    putting vertices back can make; with ``gap``, boxes that come that near count too)."""
    pairs = parallel.step_tree(x).query_pairs(radius, output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    apart = np.asarray(topo.adjacency[i, j]).ravel() == 0
    a, b = around[i[apart]], around[j[apart]]                     # (q, d) each, -1 padded
    fa = np.repeat(a, a.shape[1], axis=1).ravel()
    fb = np.tile(b, (1, b.shape[1])).ravel()
    keep = (fa >= 0) & (fb >= 0) & (fa != fb)
    fa, fb = fa[keep], fb[keep]
    m = np.int64(len(topo.faces))
    key = np.unique(np.minimum(fa, fb).astype(np.int64) * m + np.maximum(fa, fb))
    f, g = key // m, key % m
    # One axis at a time, on contiguous coordinates, each on the pairs the axes before left.
    for axis in range(3):
        coords = [x[:, axis]] + ([] if x_old is None else [x_old[:, axis]])
        corners = [c[topo.faces[:, k]] for c in coords for k in range(3)]
        lo, hi = np.minimum.reduce(corners) - gap, np.maximum.reduce(corners) + gap
        overlap = (lo[f] <= hi[g]) & (lo[g] <= hi[f])
        f, g = f[overlap], g[overlap]
    return np.stack([f, g], axis=1)


def crossing_guard(x_old: np.ndarray, x: np.ndarray, topo: Topology, around: np.ndarray,
                   radius: float, close: np.ndarray | None = None,
                   moved: np.ndarray | None = None, gap: float = 0.0) -> np.ndarray:
    """Put back (in place) the corners of close faces that cross after the step ``x_old -> x``
    (or come nearer than ``gap``, sharing no vertex);
    returns the (n,) reverted mask. ``close``: the close face pairs if already known for this
    step (put-backs only move vertices back along it, so they stay the candidates); ``moved``: if
    given, only faces with a corner in this (n,) mask can have come to cross since the last test."""
    reverted = np.zeros(len(x), dtype=bool)
    if close is None:
        close = close_face_pairs(x, topo, around, radius, x_old, gap)
    for _ in range(ROUNDS):
        pairs = close if moved is None else close[moved[topo.faces[close]].any(axis=(1, 2))]
        crossing = pairs[_violations(x_old, x, topo.faces, pairs, gap)] if len(pairs) else pairs
        if len(crossing) == 0:
            break
        corners = np.unique(topo.faces[crossing.ravel()])
        x[corners] = x_old[corners]
        reverted[corners] = True
        moved = reverted.copy()
    return reverted


def _violations(x_old, x, faces, pairs, gap) -> np.ndarray:
    """(k,) the pairs that cross at ``x``, or share no vertex and came nearer than ``gap``. Pairs
    that separating axes show farther apart than the gap skip the exact test."""
    if gap <= 0:
        return pairs_intersect(x, faces, pairs)
    apart, clear = clear_by(x, faces, pairs, gap)
    bad = np.zeros(len(pairs), dtype=bool)
    rest = np.flatnonzero(~clear)
    bad[rest] = pairs_intersect(x, faces, pairs[rest])
    near = rest[apart[rest] & ~bad[rest]]
    if len(near):
        f, g = faces[pairs[near, 0]], faces[pairs[near, 1]]
        now = triangle_distances(x[f], x[g])
        bad[near] = (now < gap) & (now < triangle_distances(x_old[f], x_old[g]))
    return bad
