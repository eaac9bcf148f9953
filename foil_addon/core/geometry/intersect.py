"""Self-intersection of a triangle mesh: AABB broad phase on k-d trees, exact narrow phase.

Exact means no tolerance anywhere: closed triangles, so faces that share no vertex and touch
(a vertex on a face, 1e-300 across it or not at all) intersect. Adjacent faces are judged by what
they share: one vertex -> they intersect only if the edge opposite the shared vertex of one meets
the other; one edge -> only if they are coplanar and fold onto each other; three vertices -> a
duplicated face, always reported. Faces with a repeated vertex index or exactly collinear corners
have no plane and are skipped (``degenerate_by_sign``; ``quality.degenerate_faces`` reports them).
Distinct vertices at the same position are not merged, so an unwelded mesh reports its seams.
The broad phase widens its searches by more than their round-off, and the float filters only
rule out pairs by a proven bound: the verdicts are those of exact arithmetic on the coordinates
(test_exact_intersect.py).
"""

from __future__ import annotations

import itertools
from typing import Iterable

import numpy as np
from scipy.spatial import cKDTree

from . import parallel
from .exact import orient, orient2
from .fans import single_sheet_fans
from .tritri import (plane_values, projection_axis, segment_triangle, separated,
                     triangles_intersect)

_CHUNK = 100_000  # pairs per exact test batch
_BROAD_CAP = 4_000_000  # candidate pairs per broad-phase piece
_MAX_BINS = 8
_PROBES = 512  # faces whose neighbours are counted to estimate a search's pairs
FANS_FROM = 1000  # pairs sharing one vertex from which their fans are looked at first
HISTORY_WINDOW = 16  # frames whose swept boxes are searched at once (the same verdicts at any
                     # window): the 20k bunny's history tests 1.5 s against 1.9 s at 8 and
                     # 2.1 s at 32, the 2k bunny's 0.28-0.45 s against 0.33-0.57 s at 8


def _slack(lo: np.ndarray, hi: np.ndarray) -> float:
    """What the box centres' and half sizes' rounding (and the trees' distances) can be off by,
    with room to spare: the searches widen by it, so closed boxes that only touch are found."""
    reach = max(float(np.abs(lo).max(initial=0.0)), float(np.abs(hi).max(initial=0.0)))
    return 16.0 * np.finfo(np.float64).eps * reach + np.finfo(np.float64).tiny


def _size_bins(h: np.ndarray) -> list[np.ndarray]:
    """Face indices grouped by box size in factors of two around the median (few groups)."""
    ref = np.median(h[h > 0]) if np.any(h > 0) else 1.0
    level = np.floor(np.log2(np.maximum(h, 1e-300) / ref)).astype(np.int64)
    level = np.clip(level, -1, _MAX_BINS - 2)
    return [np.flatnonzero(level == b) for b in np.unique(level)]


def face_boxes(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) lower and upper corners of each face's axis-aligned box. Three gathers and
    element-wise minima: reducing ``V[F]`` over its axis of three corners takes several times
    as long, and the frame tests take boxes of thousands of faces in hundreds of frames."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    lo = np.minimum(a, b)
    np.minimum(lo, c, out=lo)
    hi = np.maximum(a, b, out=a)
    np.maximum(hi, c, out=hi)
    return lo, hi


def _boxes_overlap(lo, hi, i, j) -> np.ndarray:
    """Whether the closed boxes of faces ``i`` and ``j`` overlap, pair by pair. One axis at a
    time, each on the pairs the axes before left: a third of the time of comparing whole rows
    (the 20k bunny's history tests: 55 against 147 ms over their 690 calls)."""
    keep = np.zeros(len(i), dtype=bool)
    for s in range(0, len(i), 4 * _CHUNK):  # bounded temporaries
        a, b = i[s:s + 4 * _CHUNK], j[s:s + 4 * _CHUNK]
        rows = np.arange(s, s + len(a))
        for axis in range(3):
            low, high = lo[:, axis], hi[:, axis]
            both = (low[a] <= high[b]) & (low[b] <= high[a])
            a, b, rows = a[both], b[both], rows[both]
        keep[rows] = True
    return keep


def _overlapping(pairs, lo, hi):
    """Keep the pairs (sorted i < j) whose closed boxes overlap. Each pair ordered by the
    minimum and maximum of its columns: ``np.sort`` along an axis of two took 10-20 times as
    long."""
    pairs = pairs.astype(np.int64)
    i, j = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    keep = _boxes_overlap(lo, hi, i, j)
    return np.stack([i[keep], j[keep]], axis=1)


def _parts(tree: cKDTree, ids: np.ndarray, other: cKDTree, r: float,
           rng: np.random.Generator) -> list[tuple[np.ndarray, cKDTree]]:
    """``ids`` (whose box centres ``tree`` holds, in order) in spatially compact parts, each
    with its own tree, so that no part is expected to find more than half of _BROAD_CAP pairs
    within ``r`` (sup norm) in ``other``: one crowded region must not hold millions of pairs in
    memory at once. The count is estimated from up to _PROBES random probes."""
    if len(ids) * other.n <= _BROAD_CAP // 2:
        return [(ids, tree)]
    probe = rng.choice(len(ids), min(len(ids), _PROBES), replace=False)
    near = other.query_ball_point(tree.data[probe], r, p=np.inf, return_length=True)
    pieces = min(int(np.ceil(2.0 * near.mean() * len(ids) / _BROAD_CAP)), len(ids))
    if pieces <= 1:
        return [(ids, tree)]
    return [(ids[part], cKDTree(tree.data[part]))
            for part in np.array_split(tree.indices, pieces)]


def candidate_chunks(V: np.ndarray, F: np.ndarray, faces: np.ndarray | None = None):
    """Yield arrays of face pairs (i < j) whose axis-aligned boxes overlap, in bounded chunks.

    Faces are grouped by box size (factors of two) so that one big face does not inflate the
    search radius of all the others; a crumpled mesh whose boxes all overlap is walked through in
    pieces of about _BROAD_CAP pairs instead of exhausting memory.
    """
    lo, hi = face_boxes(V, F)
    yield from box_pair_chunks(lo, hi, np.arange(len(F)) if faces is None else faces)


def box_pair_chunks(lo: np.ndarray, hi: np.ndarray, faces: np.ndarray):
    """``candidate_chunks`` for given (m, 3) closed boxes (a frame's, or swept over several).
    The searches are independent: for BATCH_FROM faces or more they take a thread each
    (``parallel.ordered``), and their chunks come in the order of one thread's (the 200k
    bunny's foil: 1.2-1.4 against 1.6-1.9 s). Test: test_quality.py::
    test_broad_phase_searches_on_threads_yield_the_same_chunks."""
    centre, hmax = (lo + hi) / 2, ((hi - lo) / 2).max(axis=1)
    bins = [faces[b] for b in _size_bins(hmax[faces])]
    trees = [cKDTree(centre[b]) for b in bins]
    radius = [hmax[b].max() for b in bins]
    rng = np.random.default_rng(0)
    slack = _slack(lo, hi)

    def searches():
        """(faces searched, their tree, the other bin or None for a bin with itself in one
        piece, radius, whether it is a bin with itself), made as the work reaches them."""
        for a in range(len(bins)):
            for b in range(a, len(bins)):
                r = (radius[a] + radius[b]) * (1.0 + 4.0 * np.finfo(np.float64).eps) + slack
                parts = _parts(trees[a], bins[a], trees[b], r, rng)
                if len(parts) == 1 and a == b:
                    yield bins[a], trees[a], None, r, True
                else:
                    yield from ((ids, sub, b, r, a == b) for ids, sub in parts)

    def search(job):
        ids, tree, b, r, same = job
        if b is None:     # a bin with itself, in one piece
            return _overlapping(ids[tree.query_pairs(r, p=np.inf, output_type="ndarray")], lo, hi)
        m = tree.sparse_distance_matrix(trees[b], r, p=np.inf, output_type="ndarray")
        i, j = ids[m["i"]], bins[b][m["j"]]
        if same:
            i, j = i[i < j], j[i < j]
        return _overlapping(np.stack([i, j], axis=1), lo, hi)

    at_once = None if len(faces) >= parallel.BATCH_FROM else 1
    yield from parallel.ordered(search, searches(), at_once)


def _same_corners(a: list, b: list) -> list:
    """[k][m] (q,) bool: corner k of the first faces is corner m of the second, from their
    corner columns ``a`` and ``b``: nine comparisons of columns take a third of the time of one
    (q, 3, 3) comparison reduced over its small axes."""
    return [[ak == bm for bm in b] for ak in a]


def _shared_corners(Fi: np.ndarray, Fj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q, 3) bool each: corner k of face i is in face j, corner m of face j is in face i."""
    same = _same_corners([Fi[:, k] for k in range(3)], [Fj[:, k] for k in range(3)])
    in_j = np.stack([same[k][0] | same[k][1] | same[k][2] for k in range(3)], axis=1)
    in_i = np.stack([same[0][m] | same[1][m] | same[2][m] for m in range(3)], axis=1)
    return in_j, in_i


def pairs_intersect(V: np.ndarray, F: np.ndarray, pairs: np.ndarray,
                    single_sheet: np.ndarray | None = None) -> np.ndarray:
    """Exact verdict for each candidate pair, taking shared vertices into account.
    ``single_sheet``: ``fans.single_sheet_fans(V, F)``, if known (else, once FANS_FROM pairs or
    more share one vertex, the fans of those vertices are looked at here); faces sharing only
    such a vertex are apart without a test. A large batch is tested in slices on threads
    (``parallel.in_slices``): each verdict reads only its own pair, so the verdicts are the same.
    Test: test_exact_intersect.py::test_verdicts_in_slices_on_threads."""
    return parallel.in_slices(lambda rows: _pairs_intersect(V, F, pairs[rows], single_sheet),
                              len(pairs))


def _pairs_intersect(V, F, pairs, single_sheet=None):
    """``pairs_intersect`` on one thread."""
    Fi, Fj = F[pairs[:, 0]], F[pairs[:, 1]]
    in_j, in_i = _shared_corners(Fi, Fj)   # vertex k of face i is also in face j, and back
    shared = in_j.sum(axis=1)
    out = shared == 3
    sel = np.flatnonzero(shared == 0)
    if len(sel):
        out[sel] = triangles_intersect(V[Fi[sel]], V[Fj[sel]])    # touching counts
    sel = np.flatnonzero(shared == 1)
    ki = np.argmax(in_j[sel], axis=1)
    if single_sheet is None and len(sel) >= FANS_FROM:
        single_sheet = single_sheet_fans(V, F, Fi[sel, ki])
    if single_sheet is not None and len(sel):
        fold = ~single_sheet[Fi[sel, ki]]     # the others meet only at that vertex
        sel, ki = sel[fold], ki[fold]
    if len(sel):
        # Rotate each face so that the shared vertex comes first; test the opposite edges.
        kj = np.argmax(in_i[sel], axis=1)
        rot = (np.arange(3)[None, :] + np.stack([ki, kj])[..., None]) % 3
        Ti = V[np.take_along_axis(Fi[sel], rot[0], axis=1)]
        Tj = V[np.take_along_axis(Fj[sel], rot[1], axis=1)]
        # They meet beyond the shared corner iff the edge opposite it in one meets the other
        # (closed: touching counts; that edge does not hold the corner). Most fans are locally
        # convex: an opposite edge strictly on one side of the other plane cannot meet it, which
        # settles most pairs before any Pluecker test.
        # Pieces of one flat face (a coarse frame on the final topology) put the edge in the
        # other's plane: there the float separation of the edge (a triangle with a repeated
        # corner) from the other face settles most pairs without exact arithmetic.
        hit = np.zeros(len(sel), dtype=bool)
        for A, B in ((Ti, Tj), (Tj, Ti)):
            d = plane_values(B, A[:, 1:])
            k = np.flatnonzero(~hit & ~((d > 0).all(axis=1) | (d < 0).all(axis=1)))
            flat = (d[k] == 0).any(axis=1)
            flat[flat] = separated(B[k[flat]], A[k[flat]][:, [1, 2, 2]])
            k = k[~flat]
            hit[k] = segment_triangle(A[k, 1], A[k, 2], B[k])
        out[sel] = hit
    sel = np.flatnonzero(shared == 2)
    if len(sel):
        # u, w shared; a, b the free vertices: a fold iff coplanar and a, b on the same side of uw.
        ka, kb = np.argmin(in_j[sel], axis=1), np.argmin(in_i[sel], axis=1)
        rows = np.arange(len(sel))
        u = V[Fi[sel][rows, (ka + 1) % 3]]
        w = V[Fi[sel][rows, (ka + 2) % 3]]
        a = V[Fi[sel][rows, ka]]
        b = V[Fj[sel][rows, kb]]
        fold = orient(u, w, a, b) == 0                      # coplanar, exactly
        if fold.any():
            k = np.flatnonzero(fold)
            axis, side_a = projection_axis(np.stack([u[k], w[k], a[k]], axis=1))
            side_b = orient2(u[k], w[k], b[k], axis)
            fold[k] = np.sign(side_a) * np.sign(side_b) > 0   # same side of uw
        out[sel] = fold
    return out


def degenerate_by_sign(V, F) -> np.ndarray:
    """(m,) bool: faces with a repeated vertex index or exactly collinear corners (no plane)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    out = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    rest = np.flatnonzero(~out)
    for s in range(0, len(rest), 4 * _CHUNK):
        rows = rest[s:s + 4 * _CHUNK]
        out[rows] = projection_axis(V[F[rows]])[1] == 0
    return out


def self_intersections(V, F, max_pairs: int | None = None) -> np.ndarray:
    """(k, 2) int64 pairs (i < j) of faces that intersect other than along shared elements.

    With ``max_pairs`` the search stops once that many are found (returned sorted, but not
    necessarily the smallest indices).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if len(F) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    ok = ~degenerate_by_sign(V, F)
    single_sheet = single_sheet_fans(V, F)
    found = [np.zeros((0, 2), dtype=np.int64)]
    total = 0
    for chunk in _batches(candidate_chunks(V, F, np.flatnonzero(ok)), _CHUNK):
        hit = chunk[pairs_intersect(V, F, chunk, single_sheet)]
        found.append(hit)
        total += len(hit)
        if max_pairs is not None and total >= max_pairs:
            break
    out = np.concatenate(found)
    out = out[np.lexsort((out[:, 1], out[:, 0]))]
    return out[:max_pairs] if max_pairs is not None else out


def _batches(chunks, size: int):
    """The pairs of ``chunks`` in batches of ``size`` (the last one smaller): the broad phase
    yields a chunk per pair of box-size groups, often a few thousand pairs, and each exact test
    costs a hundred NumPy calls however few pairs it takes.
    Test: test_quality.py::test_candidate_chunks_are_tested_in_even_batches."""
    pending, count = [], 0
    for pairs in chunks:
        for s in range(0, len(pairs), size):
            piece = pairs[s:s + size]
            pending.append(piece)
            count += len(piece)
            if count >= size:
                batch = np.concatenate(pending)
                yield batch[:size]
                pending, count = ([batch[size:]], len(batch) - size) if len(batch) > size \
                    else ([], 0)
    if count:
        yield np.concatenate(pending)


def has_self_intersection(V, F) -> bool:
    """True at the first intersecting pair found."""
    return len(self_intersections(V, F, max_pairs=1)) > 0


def intersecting_faces(V, F) -> np.ndarray:
    """(m,) bool: faces involved in at least one self-intersection."""
    mask = np.zeros(len(np.asarray(F).reshape(-1, 3)), dtype=bool)
    mask[self_intersections(V, F).reshape(-1)] = True
    return mask


def _box_candidates(lo, hi, F, faces, apart, others=None):
    """Yield pairs (rows into ``faces``, other face) whose closed boxes ``lo``/``hi`` overlap,
    other than a face with itself; with ``apart``, only other faces sharing no vertex; with
    ``others``, only those faces. Both sides are grouped by box size, as in
    ``candidate_chunks``, so that a few big faces do not widen every search; the pairs come in
    pieces of about _BROAD_CAP at most (crowded sheets, seen in the frames of a coarse mesh,
    put hundreds of faces in every box)."""
    centre, half = (lo + hi) / 2, ((hi - lo) / 2).max(axis=1)
    others = np.arange(len(F)) if others is None else np.asarray(others, dtype=np.int64)
    if len(others) == 0:
        return
    every = [(others[b], cKDTree(centre[others[b]]), half[others[b]].max())
             for b in _size_bins(half[others])]
    rng = np.random.default_rng(0)
    slack = _slack(lo, hi)
    found_rows, found_others, count = [], [], 0
    for rows in _size_bins(half[faces]):
        mine = faces[rows]
        tree = cKDTree(centre[mine])
        for near_faces, other_tree, other_half in every:
            r = (half[mine].max() + other_half) * (1.0 + 4.0 * np.finfo(np.float64).eps) + slack
            for part, sub in _parts(tree, np.arange(len(mine)), other_tree, r, rng):
                near = sub.sparse_distance_matrix(other_tree, r, p=np.inf, output_type="ndarray")
                i, j = part[near["i"]], near_faces[near["j"]]
                f = mine[i]
                keep = (f != j) & _boxes_overlap(lo, hi, f, j)
                if apart:
                    keep &= ~_shares_corner(F, f, j)
                found_rows.append(rows[i[keep]])
                found_others.append(j[keep])
                count += int(keep.sum())
                if count >= _BROAD_CAP:
                    yield np.concatenate(found_rows), np.concatenate(found_others)
                    found_rows, found_others, count = [], [], 0
    if found_rows:
        yield np.concatenate(found_rows), np.concatenate(found_others)


def _shares_corner(F, i, j) -> np.ndarray:
    """Whether faces ``i`` and ``j`` share a vertex, pair by pair (bounded temporaries).
    Test: test_quality.py::test_faces_share_a_corner_as_their_sets_say."""
    out = np.empty(len(i), dtype=bool)
    columns = [F[:, k] for k in range(3)]
    for s in range(0, len(i), 4 * _CHUNK):
        same = _same_corners([c[i[s:s + 4 * _CHUNK]] for c in columns],
                             [c[j[s:s + 4 * _CHUNK]] for c in columns])
        out[s:s + 4 * _CHUNK] = np.logical_or.reduce([m for row in same for m in row])
    return out


def _hits(V, F, mine, others, owner, hit) -> None:
    """Mark (in place) ``hit[owner]`` where face ``mine`` meets face ``others`` (exact)."""
    for s in range(0, len(mine), _CHUNK):
        pairs = np.stack([mine[s:s + _CHUNK], others[s:s + _CHUNK]], axis=1)
        hit[owner[s:s + _CHUNK][pairs_intersect(V, F, pairs)]] = True


def crossing_faces(V, F, faces: np.ndarray, apart: bool = False,
                   others: np.ndarray | None = None) -> np.ndarray:
    """(len(faces),) bool: which of ``faces`` intersect some other face of the mesh (exact);
    with ``apart``, only faces that share no vertex with them are looked at; with ``others``,
    only those faces.

    For a few changed faces of a mesh otherwise known to be free of self-intersection: their boxes
    are compared with every face's, not every pair of the mesh's."""
    return crossing_faces_in_frames([V], F, faces, apart, others)


def crossing_faces_in_frames(frames: Iterable[np.ndarray], F, faces: np.ndarray,
                             apart: bool = False, others: np.ndarray | None = None,
                             window: int = HISTORY_WINDOW) -> np.ndarray:
    """``crossing_faces`` in any of ``frames`` (positions of the same mesh): which of ``faces``
    intersect some other face in at least one of them.

    Consecutive frames of a motion differ little, so the boxes are searched once per ``window``
    frames, swept over them; each frame then keeps only those candidates whose boxes overlap in
    it, and the window's frames are tested as one mesh of copies, in one exact test (a test per
    frame took a hundred NumPy calls for a few pairs each). A face found crossing is not tested
    in later windows. The windows take a thread each (``parallel.ordered``; on the 2k bunny's
    tests as fast as one after the other, on the 20k bunny's 1.8 against 2.3 s): the verdict is
    the union of theirs.
    Test: test_quality.py::test_crossing_faces_in_frames_is_every_frame_tested_alone."""
    F = np.asarray(F, dtype=np.int64)
    faces = np.asarray(faces, dtype=np.int64)
    hit = np.zeros(len(faces), dtype=bool)
    frames = iter(frames)

    def windows():
        """Each window's frames, and the faces known to cross when its test starts."""
        while len(faces) and not hit.all():
            batch = [np.asarray(V, dtype=np.float64) for V in itertools.islice(frames, window)]
            if not batch:
                return
            yield batch, hit.copy()

    for found in parallel.ordered(lambda job: _window_hits(*job, F, faces, apart, others),
                                  windows()):
        hit |= found
    return hit


def _window_hits(batch, known, F, faces, apart, others):
    """(len(faces),) which of ``faces`` not ``known`` to cross meet another face in one of the
    frames ``batch``."""
    hit = np.zeros(len(faces), dtype=bool)
    boxes = [face_boxes(V, F) for V in batch]
    swept_lo = np.minimum.reduce([lo for lo, _ in boxes])
    swept_hi = np.maximum.reduce([hi for _, hi in boxes])
    stacked = batch[0] if len(batch) == 1 else np.concatenate(batch)
    copies = F if len(batch) == 1 else \
        (F[None] + (np.arange(len(batch)) * len(batch[0]))[:, None, None]).reshape(-1, 3)
    for rows, near in _box_candidates(swept_lo, swept_hi, F, faces, apart, others):
        live = ~(hit[rows] | known[rows])
        rows, near = rows[live], near[live]
        mine, theirs, owner = [], [], []    # the pairs in each frame's copy of the mesh
        for k, (lo, hi) in enumerate(boxes):
            keep = _boxes_overlap(lo, hi, faces[rows], near)
            mine.append(faces[rows[keep]] + k * len(F))
            theirs.append(near[keep] + k * len(F))
            owner.append(rows[keep])
        _hits(stacked, copies, np.concatenate(mine), np.concatenate(theirs),
              np.concatenate(owner), hit)
    return hit
