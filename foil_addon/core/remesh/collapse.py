"""Edge collapses in fins: take out foil that has no place on the true surface.

Where the foil closes over a gap open at both ends (between a rabbit's ears), the sheets over the
two openings meet and self-collision holds them back to back: a fin. Its area has nowhere to go
on the true surface, and a mesh of fixed connectivity cannot lose area, so the fin stayed.
Collapsing the fin's short edges takes that area out a ring at a time, and the shrink film pulls
the rest in. An edge p-q collapses into its midpoint (q's row, p's is dropped) only where

- it is shorter than ``limit`` (the caller's fraction of the level's mean edge: where a fin
  crumples, its edges shorten; a web held taut on all sides, such as the two sheets of a thin
  pillow around a plate of points, keeps them at full length and its triangles are left alone);
- both ends are free and in the fin (the caller's ``fin``: vertices in facing self-collision);
- the link condition holds (p and q share just the two corners opposite their edge), so the foil
  stays a closed 2-manifold of the same genus;
- the merged vertex gets no more than ``max_degree`` neighbours and the two opposite corners
  keep at least four;
- every face that changes keeps facing within MAX_TURN degrees of the face it replaces, with a
  minimum angle of MIN_ANGLE degrees, and crosses no other face;
- in every recorded frame (``history``) each changed face turns less than 90 degrees from the
  face it replaces and crosses no face of another sheet: the whole history is drawn with the
  final faces, so no frame may fold or cross where it did not;
- no other collapse of the call lies within a ring of it (the shortest edges first), so the
  collapses of one call change disjoint sets of faces and can be judged one by one.

Like a subdivision, a collapse is a linear map of the vertices (the merged vertex is the mean of
p and q), so every earlier frame reaches the new topology through it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from .quads import History, Quads, zone_mesh
from ..geometry.intersect import crossing_faces, crossing_faces_in_frames
from ..geometry.mesh import Topology, face_normals_areas, row_table
from ..geometry.quality import triangle_min_angles
from ..geometry.vectors import norms

MAX_TURN = 45.0    # degrees a changed face's normal may turn in the current foil
MIN_ANGLE = 15.0   # degrees: the smallest angle a changed face may have in the current foil


class Collapse(NamedTuple):
    faces: np.ndarray        # (m - 2k, 3) on the remaining vertices
    merge: sp.csr_matrix     # (n - k, n): any state before onto the remaining vertices
    kept: np.ndarray         # (n - k,) each remaining vertex's id before


def collapse_fin_edges(x: np.ndarray, topo: Topology, fin: np.ndarray, fixed: np.ndarray,
                       max_degree: int, limit: float, history: History | None = None,
                       crowded: np.ndarray | None = None) -> Collapse | None:
    """Collapse the fin edges of the foil ``x`` that qualify (see the module); None if none does.
    ``crowded``: the vertices near another sheet at some step, whose faces the frames' crossing
    test looks at (with ``history``)."""
    n = len(x)
    quads = Quads.of(topo.faces, n)
    p, q, degree = quads.p, quads.q, topo.degree
    cand = np.flatnonzero(fin[p] & fin[q] & ~fixed[p] & ~fixed[q]
                          & (degree[p] + degree[q] - 4 <= max_degree)
                          & (degree[quads.c1] > 4) & (degree[quads.c2] > 4))
    length = norms(x[p[cand]] - x[q[cand]])
    cand, length = cand[length < limit], length[length < limit]
    cand = cand[np.argsort(length, kind="stable")]
    cand = cand[link_condition(topo.adjacency, p[cand], q[cand])]
    cand = cand[_shapes_hold(x, topo, quads.take(cand))]
    chosen = quads.take(_independent(cand, p, q, row_table(topo.adjacency, np.arange(n)), n))
    restored = None       # at first every face is looked at; then only those put back
    while len(chosen.p):
        out, owner, source = _apply(topo.faces, n, chosen)
        changed = np.flatnonzero(owner >= 0)
        if restored is not None:
            restored = np.flatnonzero(np.isin(out.faces, np.searchsorted(out.kept, restored))
                                      .any(axis=1))
        hit = crossing_faces(out.merge @ x, out.faces, changed, others=restored)
        if history is not None:
            hit |= _fails_in_frames(history, out, source, changed, crowded[out.kept], restored)
        if not hit.any():
            return out
        bad = np.zeros(len(chosen.p), dtype=bool)
        bad[owner[changed[hit]]] = True
        # The others are judged again without them. Their own faces are as before, and so is
        # every face but those around the collapses taken back, which return as they were: only
        # the pairs with those can have changed, and they alone are tested.
        restored = np.concatenate([chosen.p[bad], chosen.q[bad]])
        chosen = chosen.take(np.flatnonzero(~bad))
    return None


def zone_boxes(x: np.ndarray, adjacency: sp.csr_matrix, merge: sp.csr_matrix,
               pad: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi), (m, 3) each: for each collapse of ``merge``, the box of both ends' rings in
    ``x`` (the state before), widened by ``pad``. The faces the collapse removes and those it
    makes lie in it, so a point it can let out (or in) lies there too, and a point whose
    distance to the foil changes lies within that distance of it."""
    rows = np.flatnonzero(np.diff(merge.indptr) == 2)            # merged vertices: p and q
    ends = merge.indices[merge.indptr[rows][:, None] + np.arange(2)].ravel()
    counts = np.diff(adjacency.indptr)[ends]
    first = np.cumsum(counts) - counts
    ring = adjacency.indices[np.repeat(adjacency.indptr[ends] - first, counts)
                             + np.arange(counts.sum())]
    starts = first[::2]                                           # each collapse's two rings
    lo = np.minimum.reduceat(x[ring], starts, axis=0) - pad
    hi = np.maximum.reduceat(x[ring], starts, axis=0) + pad
    return lo, hi


def points_in_boxes(tree, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Sorted indices of ``tree``'s points inside any of the boxes ``lo``/``hi`` ((m, 3) each),
    and perhaps a few more: those within the cube around each box."""
    found = tree.query_ball_point((lo + hi) / 2, ((hi - lo) / 2).max(axis=1), p=np.inf)
    return np.unique(np.concatenate([np.asarray(f, dtype=np.int64) for f in found]
                                    + [np.zeros(0, dtype=np.int64)]))


def link_condition(adjacency: sp.csr_matrix, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Whether the ends of each edge p-q share exactly two neighbours (the corners of its two
    faces): merging them then leaves a 2-manifold."""
    if len(p) == 0:
        return np.zeros(0, dtype=bool)
    shared = np.asarray(adjacency[p].multiply(adjacency[q]).sum(axis=1)).ravel()
    return shared == 2


def _independent(cand: np.ndarray, p: np.ndarray, q: np.ndarray, ring: np.ndarray,
                 n: int) -> np.ndarray:
    """A maximal subset of the candidate edges (shortest first) no two of which have ends within
    a ring of each other: rounds of those that rank first among the candidates within a ring of
    their ends, each round blocking the ring around its choices."""
    chosen = []
    blocked = np.zeros(n, dtype=bool)
    while len(cand):
        rank = np.arange(len(cand))
        first = np.full(n, len(cand))
        np.minimum.at(first, p[cand], rank)
        np.minimum.at(first, q[cand], rank)
        near = np.minimum(first, first[ring].min(axis=1))
        take = cand[(near[p[cand]] == rank) & (near[q[cand]] == rank)]
        chosen.append(take)
        blocked[np.concatenate([p[take], q[take]])] = True
        blocked |= blocked[ring].any(axis=1)
        cand = cand[~blocked[p[cand]] & ~blocked[q[cand]]]
    return np.concatenate(chosen) if chosen else cand


def _shapes_hold(x: np.ndarray, topo: Topology, chosen: Quads) -> np.ndarray:
    """(k,) whether every face that changes with each collapse keeps facing and stays well shaped
    in the current foil, with p and q merged at their midpoint."""
    around = row_table(topo.face_scatter, -1)
    fan = np.concatenate([around[chosen.p], around[chosen.q]], axis=1)        # (k, w)
    valid = (fan >= 0) & (fan != chosen.f1[:, None]) & (fan != chosen.f2[:, None])
    corners = topo.faces[np.where(valid, fan, 0)]                              # (k, w, 3)
    mid = 0.5 * (x[chosen.p] + x[chosen.q])
    merged = (corners == chosen.p[:, None, None]) | (corners == chosen.q[:, None, None])
    old = x[corners]                                                           # (k, w, 3, 3)
    new = np.where(merged[..., None], mid[:, None, None, :], old)
    tris = np.arange(old.size // 3).reshape(-1, 3)
    n_old = face_normals_areas(old.reshape(-1, 3), tris)[0]
    n_new, area = face_normals_areas(new.reshape(-1, 3), tris)
    good = ((np.einsum("ij,ij->i", n_old, n_new) > np.cos(np.radians(MAX_TURN))) & (area > 0)
            & (triangle_min_angles(new.reshape(-1, 3), tris) >= MIN_ANGLE))
    return (good.reshape(fan.shape) | ~valid).all(axis=1)


def _apply(faces: np.ndarray, n: int, chosen: Quads) -> tuple[Collapse, np.ndarray, np.ndarray]:
    """The collapses ``chosen``; also, for each new face, the collapse that changed it (-1: none)
    and the face it was before (vertex ids before)."""
    relabel = np.arange(n)
    relabel[chosen.p] = chosen.q
    gone = np.zeros(len(faces), dtype=bool)
    gone[chosen.f1] = gone[chosen.f2] = True
    which = np.full(n, -1)
    which[chosen.p] = which[chosen.q] = np.arange(len(chosen.p))
    source = faces[~gone]
    keep = np.ones(n, dtype=bool)
    keep[chosen.p] = False
    index = np.cumsum(keep) - 1
    kept = np.flatnonzero(keep)
    rows = np.concatenate([index[kept], index[chosen.q]])
    cols = np.concatenate([kept, chosen.p])
    vals = np.ones(len(rows))
    vals[index[chosen.q]] = 0.5                  # q's row: the mean of p and q
    vals[len(kept):] = 0.5
    merge = sp.csr_matrix((vals, (rows, cols)), shape=(len(kept), n))
    return Collapse(index[relabel[source]], merge, kept), which[source].max(axis=1), source


def _fails_in_frames(history: History, out: Collapse, source: np.ndarray, changed: np.ndarray,
                     crowded: np.ndarray, restored: np.ndarray | None = None) -> np.ndarray:
    """(len(changed),) whether each changed face, in some recorded frame, turns 90 degrees or
    more from the face it replaces, or crosses a face that has a ``crowded`` corner and shares
    no corner with it. With ``restored``, faces that passed all of it before, judged again
    against those faces only (their turns are as before)."""
    among = np.flatnonzero(crowded[out.faces].any(axis=1))
    hit = np.zeros(len(changed), dtype=bool)
    if restored is not None:
        among = np.intersect1d(among, restored)
        if len(among) == 0:
            return hit
    ids, local, mine, others = zone_mesh(out.faces, changed, among)
    cols = np.union1d(out.merge[ids].indices, source[changed].ravel())
    rows = out.merge[ids][:, cols]                              # zone vertices from ``cols``
    before = np.searchsorted(cols, source[changed])

    def zone_frames():
        """The zone in each frame, its turns judged on the way: one pass over the history (a
        crossing test that stops early has found every face crossing)."""
        for frame in history(cols):
            zone = rows @ frame
            if restored is None:
                turned = np.einsum("ij,ij->i", face_normals_areas(zone, local[mine])[0],
                                   face_normals_areas(frame, before)[0])
                hit[turned <= 0.0] = True
            yield zone

    crossed = crossing_faces_in_frames(zone_frames(), local, mine, apart=True, others=others)
    return hit | crossed
