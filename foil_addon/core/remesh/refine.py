"""Local refinement: split the foil's stretched edges at their midpoints while it contracts.

The foil's vertex count is fixed per level, but where it reaches into a concave part (the neck of
a cow, the gap under a rabbit's ears) its triangles stretch, and a long edge cuts the corner it
should follow. Splitting an edge at its midpoint is the paper's midpoint subdivision done locally:
the surface stays exactly what it was (the new vertex lies on the old edge, the new triangles are
halves of the old ones), so every recorded frame stays as valid as it was, and the split is a
linear map of the vertices, like the subdivision's, through which the history reaches the final
topology.

An edge is split only where

- it is longer than ``limit`` (the caller's multiple of the level's mean edge);
- no vertex would get more neighbours than ``max_degree`` (the opposite corners gain one each):
  the level's time step was chosen for its largest vertex degree (the Gershgorin bound of
  ``forces.omega_max`` grows with it), so that bound stays valid, and the triangles around a
  vertex do not crowd;
- it is the longest candidate of both its faces, so the splits of one call share no face;
- its ends are not both in ``keep_out`` (the caller's fin vertices, whose edges collapse instead).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .quads import Quads
from ..geometry.vectors import norms


def _earlier_uses(order: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """For each entry, how many entries with the same id come before it in ``order``."""
    by = np.lexsort((order, ids))
    sorted_ids = ids[by]
    start = np.flatnonzero(np.r_[True, sorted_ids[1:] != sorted_ids[:-1]])
    count = np.empty(len(ids), dtype=np.int64)
    count[by] = np.arange(len(ids)) - np.repeat(start, np.diff(np.r_[start, len(ids)]))
    return count


def split_long_edges(x: np.ndarray, faces: np.ndarray, degree: np.ndarray, limit: float,
                     max_degree: int, budget: int, keep_out: np.ndarray | None = None
                     ) -> tuple[np.ndarray, sp.csr_matrix] | None:
    """Split at most ``budget`` edges longer than ``limit``, the longest first.

    Returns the new faces (the old ones first, in place, then two per split) and the (n + k, n)
    prolongation whose first n rows are the identity and whose last k rows are the midpoints;
    None if no edge qualifies.
    """
    n = len(x)
    quads = Quads.of(faces, n)
    length = norms(x[quads.p] - x[quads.q])
    candidate = np.flatnonzero((length > limit) & (degree[quads.c1] < max_degree)
                               & (degree[quads.c2] < max_degree)
                               & (True if keep_out is None
                                  else ~(keep_out[quads.p] & keep_out[quads.q])))
    if len(candidate) == 0 or budget <= 0:
        return None
    candidate = candidate[np.argsort(-length[candidate], kind="stable")]
    # Rank 0 is the longest: an edge is split when it ranks first on both its faces.
    rank = np.arange(len(candidate))
    best = np.full(len(faces), len(candidate))
    np.minimum.at(best, quads.f1[candidate], rank)
    np.minimum.at(best, quads.f2[candidate], rank)
    first = (best[quads.f1[candidate]] == rank) & (best[quads.f2[candidate]] == rank)
    # Several splits may share an opposite corner: the longest take the degree it has left.
    chosen = candidate[first]
    corner = np.concatenate([quads.c1[chosen], quads.c2[chosen]])
    order = np.arange(len(chosen))               # rank order: the longest first
    before = _earlier_uses(np.concatenate([2 * order, 2 * order + 1]), corner)
    room = (degree[corner] + 1 + before <= max_degree).reshape(2, -1).all(axis=0)
    chosen = chosen[room][:budget]
    if len(chosen) == 0:
        return None
    q = quads.take(chosen)
    k = len(chosen)
    mid = n + np.arange(k)
    new_faces = np.array(faces, dtype=np.int64, copy=True)
    new_faces[q.f1] = np.stack([q.p, mid, q.c1], axis=1)      # (p, q, c1) -> (p, m, c1), (m, q, c1)
    new_faces[q.f2] = np.stack([q.q, mid, q.c2], axis=1)      # (q, p, c2) -> (q, m, c2), (m, p, c2)
    new_faces = np.concatenate([new_faces, np.stack([mid, q.q, q.c1], axis=1),
                                np.stack([mid, q.p, q.c2], axis=1)])
    rows = np.concatenate([np.arange(n), mid, mid])
    cols = np.concatenate([np.arange(n), q.p, q.q])
    vals = np.concatenate([np.ones(n), np.full(2 * k, 0.5)])
    prolong = sp.csr_matrix((vals, (rows, cols)), shape=(n + k, n))
    return new_faces, prolong
