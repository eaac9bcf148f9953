"""Edge flips that raise the worst angles of the finished foil without moving a vertex.

The foil keeps the connectivity of the subdivided sphere it started as. Around features and pins
some vertices end with too many or too few neighbours, and no smoothing gives their triangles good
angles. Two triangles that meet at a shallow angle can trade their shared edge for the other
diagonal of their quad: where that raises the smaller of their minimum angles, the mesh is better
and the surface moves by no more than the thin tetrahedron of the four corners. A flip is made
only where

- the two faces meet within MAX_DIHEDRAL degrees of flat in the final foil, and so do the two
  new ones;
- the other diagonal is not an edge already (which also keeps every vertex at three neighbours);
- no cloud point would end outside the new faces by more than ``allowance`` and by more than it
  is outside the old ones (a point in the tetrahedron a flip cuts off, or one a hair outside);
- in every recorded frame the two new triangles face the way the old pair does, and neither
  pair is folded sharper than FRAME_DIHEDRAL: the whole history is drawn with the final faces
  (one mesh, one shape key per frame), so no frame may fold where it did not;
- the new faces cross no other face of the final foil (exact test);
- where another sheet of foil came near the quad at some step (the caller's ``crowded``
  vertices), a frame could cross itself where the tetrahedron meets that sheet: those flips
  wait for a last pass in which the new faces are also tested exactly, in every recorded frame,
  against the faces of other sheets there. That costs a test per frame, so it is kept for the
  pairs among the worst CROWDED_WORST percent of triangles, which set the 5th percentile.

Flips go in rounds of edges that share no face, the largest gains first.
"""

from __future__ import annotations

import itertools
from typing import Iterable

import numpy as np
from scipy.spatial import cKDTree

from ..geometry.intersect import crossing_faces, crossing_faces_in_frames
from .quads import History, Quads, Supports, zone_mesh
from ..geometry.quality import triangle_min_angles
from ..geometry.vectors import cross, norms

MAX_DIHEDRAL = 30.0    # degrees between the two faces' normals in the final foil
FRAME_DIHEDRAL = 90.0  # degrees between them in any recorded frame
MIN_GAIN = 0.1         # degrees a flip must add to the pair's smaller minimum angle
MAX_ROUNDS = 20
SEARCH_CHUNK = 4096  # quads per neighbour search for cloud points

CROWDED_ROUNDS = 1   # rounds of the last pass (each tests every frame exactly), for pairs
CROWDED_WORST = 10.0  # among this percentile of the foil's worst triangles only

def _keeps_facing(P, Q, C1, C2, max_dihedral: float) -> np.ndarray:
    """Whether the quads (corner positions, any leading shape) are folded no sharper than
    ``max_dihedral`` degrees along either diagonal, and both flipped triangles face the way the
    pair does: the tetrahedron of the four corners is thin, before and after the flip."""
    def within(u, v):
        lengths = norms(u) * norms(v)
        return (np.einsum("...k,...k->...", u, v) >= np.cos(np.radians(max_dihedral)) * lengths) \
            & (lengths > 0)

    n1, n2 = cross(Q - P, C1 - P), cross(P - Q, C2 - Q)
    g1, g2 = cross(C2 - P, C1 - P), cross(C1 - Q, C2 - Q)
    pair = n1 + n2
    return (within(n1, n2) & within(g1, g2) & (np.einsum("...k,...k->...", g1, pair) > 0)
            & (np.einsum("...k,...k->...", g2, pair) > 0))


def _gain(x, quads: Quads) -> np.ndarray:
    """Degrees a flip adds to the smaller minimum angle of each pair."""
    faces = np.stack([quads.p, quads.q, quads.c1], axis=1), np.stack([quads.q, quads.p, quads.c2], axis=1)
    old = np.minimum(*(triangle_min_angles(x, f) for f in faces))
    new = np.minimum(*(triangle_min_angles(x, f) for f in quads.flipped()))
    return new - old


def _exposes(x, quads: Quads, tree: cKDTree, points: np.ndarray, allowance: float) -> np.ndarray:
    """Whether a flip would leave a cloud point near its quad farther than ``allowance`` outside,
    and farther out than it is now. Outside a pair of faces means above both planes where their
    edge is a valley, above either where it is a ridge; a ridge flipped becomes a valley."""
    corners = x[np.stack([quads.p, quads.q, quads.c1, quads.c2], axis=1)]      # (c, 4, 3)
    centre = corners.mean(axis=1)
    radius = norms(corners - centre[:, None]).max(axis=1)
    exposes = np.zeros(len(radius), dtype=bool)
    # Quads of like size together, so that one large quad does not widen every search.
    for rows in np.array_split(np.argsort(radius), max(1, len(radius) // SEARCH_CHUNK)):
        if len(rows) == 0:
            continue
        near = cKDTree(centre[rows]).sparse_distance_matrix(tree, float(radius[rows].max()),
                                                            output_type="ndarray")
        i, j = rows[near["i"]], near["j"]
        keep = near["v"] <= radius[i]
        i, j = i[keep], j[keep]
        exposes[i[_cuts(corners[i], points[j], allowance)]] = True
    return exposes


def _cuts(corners: np.ndarray, s: np.ndarray, allowance: float) -> np.ndarray:
    """For each quad (corners p, q, c1, c2) and point s: whether the flip leaves s outside."""
    P, Q, C1, C2 = (corners[:, k] for k in range(4))

    def height(s, a, b, c):      # signed distances of s above the planes of (a, b, c)
        n = cross(b - a, c - a)
        return np.einsum("ik,ik->i", s - a, n) / np.maximum(norms(n), 1e-300)

    old = np.stack([height(s, P, Q, C1), height(s, Q, P, C2)])
    new = np.stack([height(s, P, C2, C1), height(s, Q, C1, C2)])
    ridge = height(C2, P, Q, C1) < 0
    outside_old = np.where(ridge, old.max(axis=0), old.min(axis=0))
    outside_new = np.where(ridge, new.min(axis=0), new.max(axis=0))
    return (outside_new > allowance) & (outside_new > outside_old)


def _independent(quads: Quads, gain: np.ndarray, n_faces: int, n: int) -> np.ndarray:
    """Rows of candidates that share no face with a better one, nor their new edge."""
    order = np.argsort(-gain, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    best = np.full(n_faces, len(order), dtype=np.int64)
    np.minimum.at(best, quads.f1, rank)
    np.minimum.at(best, quads.f2, rank)
    rows = np.flatnonzero((best[quads.f1] == rank) & (best[quads.f2] == rank))
    rows = rows[np.argsort(rank[rows], kind="stable")]           # best first
    c1, c2 = quads.c1[rows], quads.c2[rows]
    _, first = np.unique(np.minimum(c1, c2) * n + np.maximum(c1, c2), return_index=True)
    return rows[np.sort(first)]


def improve_by_flips(x: np.ndarray, faces: np.ndarray, points: np.ndarray, tree: cKDTree,
                     allowance: float, history: History,
                     crowded: np.ndarray | None = None,
                     supports: Supports | None = None) -> tuple[np.ndarray, int]:
    """Faces of the foil ``x`` with diagonals flipped where that raises the worst angles, and
    the number of flips made. ``tree`` is a k-d tree of the cloud ``points``; ``crowded`` (n,)
    marks vertices where another sheet of foil came close at some step: their quads are flipped
    only in a last pass that tests the new faces in every frame of ``history`` exactly (except
    in frames of a coarser mesh where ``supports`` puts the quad inside one face). Each
    round's new faces are tested against the final foil: a flip whose faces would cross another
    is taken back and not tried again."""
    faces = np.array(faces, dtype=np.int64, copy=True)
    n = len(x)
    crowded = np.zeros(n, dtype=bool) if crowded is None else crowded
    refused = np.zeros(0, dtype=np.int64)     # keys of edges whose flip crossed the foil

    made = 0
    for near_crowd, rounds in ((False, MAX_ROUNDS), (True, CROWDED_ROUNDS)):
        if near_crowd and not crowded.any():
            break
        crossing = _crossing_in_frames(x, history, crowded, supports) if near_crowd else \
            (lambda faces, changed, among=None: crossing_faces(x, faces, changed, others=among))
        for _ in range(rounds):
            chosen = _candidates(x, faces, points, tree, allowance, history, crowded, near_crowd,
                                 refused)
            if chosen is None:
                break
            live, crossed_keys = _flip_unless_crossing(faces, chosen, crossing)
            refused = np.concatenate([refused, crossed_keys])
            made += live
    return faces, made


def _candidates(x, faces, points, tree, allowance, history, crowded, near_crowd, refused):
    """The independent flips worth making (None if there are none): away from ``crowded``
    vertices, or (``near_crowd``) only those touching them."""
    n = len(x)
    quads = Quads.of(faces, n)
    new_keys = np.minimum(quads.c1, quads.c2) * n + np.maximum(quads.c1, quads.c2)
    fresh = (quads.c1 != quads.c2) & ~np.isin(quads.keys, refused)
    touches = crowded[quads.p] | crowded[quads.q] | crowded[quads.c1] | crowded[quads.c2]
    fresh &= touches if near_crowd else ~touches
    fresh &= quads.keys[np.minimum(np.searchsorted(quads.keys, new_keys),     # not an edge yet
                                   len(quads.keys) - 1)] != new_keys
    if near_crowd:
        angles = triangle_min_angles(x, faces)
        fresh &= np.minimum(angles[quads.f1], angles[quads.f2]) <= np.percentile(angles,
                                                                                CROWDED_WORST)
    rows = np.flatnonzero(fresh)
    rows = rows[_keeps_facing(*(x[a[rows]] for a in quads[:4]), MAX_DIHEDRAL)]
    gain = _gain(x, quads.take(rows))
    rows, gain = rows[gain > MIN_GAIN], gain[gain > MIN_GAIN]
    keep = ~_exposes(x, quads.take(rows), tree, points, allowance)
    rows, gain = rows[keep], gain[keep]
    if len(rows):
        corners = np.concatenate([a[rows] for a in quads[:4]])
        ok = np.ones(len(rows), dtype=bool)
        for frame in history(corners):
            ok &= _keeps_facing(*frame.reshape(4, len(rows), 3), FRAME_DIHEDRAL)
        rows, gain = rows[ok], gain[ok]
    if len(rows) == 0:
        return None
    return quads.take(rows[_independent(quads.take(rows), gain, len(faces), n)])


def _crossing_in_frames(x, history: History, crowded: np.ndarray, supports: Supports | None):
    """``crossing(faces, changed, among)`` for flips near crowded vertices: whether each changed
    face crosses another face of the final foil ``x``, or, in any recorded frame, a face of
    another sheet: one with a crowded corner (where the other sheet came close) and no corner in
    common (folds next to a flip are what ``_keeps_facing`` bounds in every frame, here as
    anywhere); with ``among``, only those faces are looked at. ``changed`` holds the first new
    face of each flip, then the second ones, in the same order."""
    def crossing(faces, changed, among=None):
        hit = crossing_faces(x, faces, changed, others=among)
        other_sheets = crowded[faces].any(axis=1)
        ids, sub, mine, others = zone_mesh(faces, changed, np.flatnonzero(other_sheets)
                                       if among is None else among[other_sheets[among]])
        others = None if among is None else others
        per_frame = supports(ids) if supports is not None else itertools.repeat(None)
        for support, frames in _by_level(per_frame, history(ids)):
            test = np.ones(len(mine), dtype=bool) if support is None else \
                ~_inside_one_face(support, sub[mine])
            hit[test] |= crossing_faces_in_frames(frames, sub, mine[test], apart=True,
                                                  others=others)
        return hit
    return crossing


def _by_level(supports: Iterable, frames: Iterable[np.ndarray]):
    """(support, frames) for each run of consecutive frames that share one support array."""
    for _, run in itertools.groupby(zip(supports, frames), key=lambda pair: id(pair[0])):
        support, first = next(run)
        yield support, itertools.chain([first], (frame for _, frame in run))


def _inside_one_face(support: np.ndarray, new_faces: np.ndarray) -> np.ndarray:
    """Which of the new faces (first faces of the flips, then second ones) belong to a quad whose
    four corners lie in one face of a coarser frame: there both new triangles cover the same
    piece of that face as the old pair, which a valid frame keeps clear of every other face.
    (Each old face lies in one coarser face and is not degenerate in any frame, so its corners
    there are made of that face's three vertices; a quad made of three in all is inside it. That
    holds only while subdivisions and splits are all that came since the frame: ``support`` is
    given only for such frames.)"""
    half = len(new_faces) // 2
    ids = np.sort(np.concatenate([support[new_faces[:half]], support[new_faces[half:]]],
                                 axis=1).reshape(half, -1), axis=1)
    distinct = (ids >= 0) & np.concatenate([np.ones((half, 1), dtype=bool),
                                            ids[:, 1:] != ids[:, :-1]], axis=1)
    return np.tile(distinct.sum(axis=1) == 3, 2)


def _flip_unless_crossing(faces, chosen: Quads, crossing) -> tuple[int, np.ndarray]:
    """Flip ``chosen`` in ``faces`` (in place), then take back every flip whose new faces
    ``crossing(faces, changed, among)`` finds crossing. Returns how many flips stayed and the
    keys of those taken back."""
    old1, old2 = faces[chosen.f1], faces[chosen.f2]
    faces[chosen.f1], faces[chosen.f2] = chosen.flipped()
    live = np.ones(len(chosen.p), dtype=bool)
    taken_back = np.zeros(0, dtype=np.int64)
    restored = None       # at first every face is looked at; then only those put back
    while live.any():     # taking a flip back can expose its old faces to a new one
        ids = np.flatnonzero(live)
        changed = np.concatenate([chosen.f1[ids], chosen.f2[ids]])
        bad = ids[crossing(faces, changed, restored).reshape(2, -1).any(axis=0)]
        if len(bad) == 0:
            break
        faces[chosen.f1[bad]], faces[chosen.f2[bad]] = old1[bad], old2[bad]
        live[bad] = False
        taken_back = np.concatenate([taken_back, chosen.keys[bad]])
        restored = np.concatenate([chosen.f1[bad], chosen.f2[bad]])
    return int(live.sum()), taken_back
