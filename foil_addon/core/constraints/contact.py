"""Constraints that go beyond the paper's model and make it hold on real clouds.

- Support contact: the obstacles are the cloud points and the "strings" between neighbouring
  points (sampled densely, see ``obstacles.py``). Every free foil vertex carries a contact ball
  of radius ``reach`` resting on it from outside, which obstacles may not enter; the vertex is
  pushed out until its ball is empty. Neighbouring disks overlap, so
  the foil's triangles cannot slip between points, and isolated pins hold the membrane between
  them through the strings instead of letting it collapse into spikes.
- Self-collision: facing sheets of the foil are kept ``gap`` apart, so thin clouds end as pillows.
- Snapping (the paper's Section 3.3): a free vertex within ``tolerance`` of a point moves onto it and
  becomes fixed, one vertex per point.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import parallel
from ..geometry.closest import AB, AC, E, F, G, INV, FaceFrames
from ..geometry.mesh import Topology, face_normals_areas, row_table
from ..geometry.neighbour_list import NeighbourList
from ..geometry.vectors import cross, dot, dot3, norms
from ..model import levels

SUPPORT_NEIGHBOURS = 16
COARSE_THICKNESS = 0.3      # mean edges: how far a coarse level's foil floats off the points
DENSE_POINTS_PER_VERTEX = 1.0  # see level_is_dense
FLOAT_POINTS_PER_VERTEX = 4.0  # where the cloud has more points than this per planned vertex
SAME_SHEET_COS = 0.5   # colliding vertices whose normals agree this well lie on one sheet


def floats(n_points: int, planned_vertices: int, coarse: bool) -> bool:
    """Whether a level's foil floats COARSE_THICKNESS of an edge off the obstacles rather than
    ``contact_thickness``: a coarse level with more than FLOAT_POINTS_PER_VERTEX cloud points per
    planned vertex. Resting a hair above them, a coarse face's chords cut through the points
    between its corners at every step, and the enclosure guard puts much of the foil back
    (``bench/coarse_contact.py``). Once such a level has settled it lands (the simulation's
    ``_landed``); the finest level keeps the thickness that bounds the distance error.
    Test: tests/core/test_coarse_contact.py."""
    return coarse and n_points > FLOAT_POINTS_PER_VERTEX * planned_vertices


def level_floats(n_points: int, plan: levels.Plan, level: int) -> bool:
    """``floats`` for level ``level`` of ``plan``: the one rule the simulation (which level
    floats) and the progress estimate (which iteration counts to expect) share."""
    return floats(n_points, levels.planned_vertices(plan, level), level < plan.subdivisions)


def level_is_dense(n_points: int, plan: levels.Plan, level: int) -> bool:
    """Whether level ``level`` of ``plan`` is a coarse level with at least DENSE_POINTS_PER_VERTEX
    cloud points per planned vertex (every floating level is): its shape rests on the cloud
    closely enough that the next level's vertices refine it, so it need not settle as closely
    as a membrane stretched between a sparse cloud's pins (the 4 coplanar points of the
    benchmark end 2.9 times farther off when their coarse level stops early).
    Test: test_coarse_contact.py::test_only_a_coarse_level_over_a_cloud_denser_than_itself_ends_early.
    """
    return (level < plan.subdivisions
            and n_points >= DENSE_POINTS_PER_VERTEX * levels.planned_vertices(plan, level))


def support_contact(x: np.ndarray, normals: np.ndarray, free: np.ndarray,
                    neighbours: NeighbourList, points: np.ndarray, reach: float,
                    thickness: float) -> np.ndarray:
    """Outward push that empties each free vertex's contact ball of obstacles.

    The contact ball has radius ``reach`` and sits on the vertex from outside (centre x + R n); an
    obstacle at height a above the tangent plane and lateral distance b is cleared by moving the
    vertex out by a - R + sqrt((R + t)^2 - b^2). Near the vertex this is the tangent-plane test
    (a + t); towards the rim it fades continuously, so obstacles entering the ball never kick the
    vertex. ``neighbours`` lists the obstacles ``points`` near each vertex. Returns the (n,)
    outward correction (0 where nothing touched).
    """
    push = np.zeros(len(x))
    ids = np.flatnonzero(free)
    if len(ids) == 0:
        return push
    radius = reach + thickness
    dist, idx = neighbours.query(x, ids, SUPPORT_NEIGHBOURS, 2.0 * radius)

    def clearances(rows):     # each vertex's reads only its own row: large batches on threads
        found = np.isfinite(dist[rows])
        q = points[np.where(found, idx[rows], 0)] - x[ids[rows], None, :]
        a = np.einsum("ikj,ij->ik", q, normals[ids[rows]])
        b2 = np.maximum(np.where(found, dist[rows], 0.0) ** 2 - a * a, 0.0)
        inside = found & (b2 < radius * radius)
        clear = a - reach + np.sqrt(np.maximum(radius * radius - b2, 0.0))
        return np.maximum(np.where(inside, clear, 0.0).max(axis=1), 0.0)
    push[ids] = parallel.in_slices(clearances, len(ids))
    return push


def self_collision(x: np.ndarray, normals: np.ndarray, free: np.ndarray, topo: Topology,
                   gap: float) -> np.ndarray:
    """(n, 3) displacement keeping the foil's non-adjacent vertices ``gap`` apart.

    A pair of non-adjacent vertices closer than ``gap`` collides when each lies behind the other's
    tangent plane. Where their normals point apart, these are two sheets closing in from the
    inside, as a foil flattening onto a plate does: each free vertex moves out along its own normal
    by its share of the overlap. Where the normals agree (cosine above SAME_SHEET_COS), the pair is
    one sheet crowding on a convex part (there any two close vertices pass the test): they move
    apart within their tangent planes instead, since pushing them out along the normals lifts
    them off the cloud. Sheets that face each other with their outsides (the two walls of a dent)
    are left alone: pressure already pulls them apart.
    """
    shift = np.zeros_like(x)
    i, j, d = colliding_pairs(x, normals, topo, gap)
    keep = free[i] | free[j]
    i, j, d = i[keep], j[keep], d[keep]
    if len(i) == 0:
        return shift
    length = norms(d)
    same = dot(normals[i], normals[j]) > SAME_SHEET_COS
    wi, wj = free[i].astype(float), free[j].astype(float)
    share = (gap - length) / np.maximum(wi + wj, 1.0)
    # Facing sheets: out along each vertex's own normal.
    f = ~same
    facing = _pair_mean(len(x), i[f], j[f], wi[f], wj[f], share[f][:, None] * normals[i[f]],
                        share[f][:, None] * normals[j[f]])
    # One sheet crowding: apart along the line between them, then into the tangent plane.
    unit = d[same] / np.maximum(length[same], 1e-300)[:, None]
    apart = share[same][:, None] * unit
    crowded = _pair_mean(len(x), i[same], j[same], wi[same], wj[same], -apart, apart)
    crowded -= dot(crowded, normals)[:, None] * normals
    return facing + crowded


def colliding_pairs(x: np.ndarray, normals: np.ndarray, topo: Topology,
                    gap: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs i < j of non-adjacent vertices nearer than ``gap``, each behind the other's tangent
    plane, and d = x[j] - x[i]: where self-collision acts."""
    pairs = parallel.step_tree(x).query_pairs(gap, output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[j] - x[i]
    keep = ((dot(normals[i], d) < 0) & (dot(normals[j], d) > 0)
            & (np.asarray(topo.adjacency[i, j]).ravel() == 0))
    return i[keep], j[keep], d[keep]


def facing_vertices(x: np.ndarray, normals: np.ndarray, topo: Topology, gap: float) -> np.ndarray:
    """(n,) vertices of colliding pairs whose normals are more than 120 degrees apart: the two
    sheets of a fin."""
    facing = np.zeros(len(x), dtype=bool)
    i, j, _ = colliding_pairs(x, normals, topo, gap)
    keep = dot(normals[i], normals[j]) < -SAME_SHEET_COS
    facing[i[keep]] = facing[j[keep]] = True
    return facing


def _scatter_mean(n: int, *groups) -> np.ndarray:
    """(n, 3) per-vertex mean of moves scattered by bincount. Each group is (index, weight,
    moves): move k goes to vertex index[k], already multiplied by weight[k], which counts it;
    the groups' sums are added in order."""
    count = sum(np.bincount(index, weight, minlength=n) for index, weight, _ in groups)
    total = np.empty((n, 3))
    for axis in range(3):
        total[:, axis] = sum(np.bincount(index, moves[:, axis], minlength=n)
                             for index, _, moves in groups)
    return total / np.maximum(count, 1.0)[:, None]


def _pair_mean(n: int, i: np.ndarray, j: np.ndarray, wi: np.ndarray, wj: np.ndarray,
               move_i: np.ndarray, move_j: np.ndarray) -> np.ndarray:
    """(n, 3) each vertex's moves over its pairs (weights ``wi``/``wj``: 1 if free), averaged."""
    return _scatter_mean(n, (i, wi, wi[:, None] * move_i), (j, wj, wj[:, None] * move_j))


def snap(x: np.ndarray, fixed: np.ndarray, snapped_point: np.ndarray, taken: np.ndarray,
         tree: cKDTree, points: np.ndarray, point_ids: np.ndarray, tolerance: float,
         topo: Topology) -> int:
    """Snap free vertices within ``tolerance`` onto untaken points, in place; return how many.

    A point takes at most one vertex (the nearest), and a snap that would flip one of the vertex's
    triangles is refused, so snapping never makes degenerate or inverted faces.
    """
    free = np.flatnonzero(~fixed)
    if len(free) == 0:
        return 0
    dist, local = tree.query(x[free], k=1, distance_upper_bound=tolerance,
                             workers=parallel.workers(len(free)))
    hit = np.isfinite(dist)
    if not hit.any():
        return 0
    verts, local, dist = free[hit], local[hit], dist[hit]
    pid = point_ids[local]
    open_ = ~taken[pid]
    verts, local, pid, dist = verts[open_], local[open_], pid[open_], dist[open_]
    if len(verts) == 0:
        return 0
    order = np.lexsort((dist, pid))
    _, first = np.unique(pid[order], return_index=True)
    pick = order[first]
    verts, local, pid = verts[pick], local[pick], pid[pick]

    before, _ = face_normals_areas(x, topo.faces)
    trial = x.copy()
    trial[verts] = points[local]
    after, area = face_normals_areas(trial, topo.faces)
    bad_face = (np.einsum("ij,ij->i", before, after) < 0.5) | (area <= 0)
    bad_vertex = (topo.face_scatter @ bad_face.astype(float)) > 0
    ok = ~bad_vertex[verts]
    verts, local, pid = verts[ok], local[ok], pid[ok]
    x[verts] = points[local]
    fixed[verts] = True
    snapped_point[verts] = pid
    taken[pid] = True
    return len(verts)


def tangential_smoothing(x: np.ndarray, normals: np.ndarray, free: np.ndarray, topo: Topology,
                         lam: float, passes: int = 1) -> np.ndarray:
    """The move of ``passes`` Laplacian (umbrella) passes restricted to the tangent plane, fixed
    vertices excluded.

    Moving only tangentially evens out the triangles without shrinking the foil. Each pass moves
    a vertex ``lam`` of the tangential way to its neighbours' centroid, so each pass reaches one
    ring further. The tangent planes (``normals``) stay those of ``x`` throughout, so the summed
    move is tangent to them and no normals are recomputed between passes.
    """
    inverse_degree = (1.0 / np.maximum(topo.degree, 1))[:, None]
    y = x
    for _ in range(passes):
        delta = (topo.adjacency @ y) * inverse_degree - y
        delta -= np.einsum("ij,ij->i", delta, normals)[:, None] * normals
        delta[~free] = 0.0
        y = y + lam * delta
    return y - x


def point_face_contact(x: np.ndarray, free: np.ndarray, topo: Topology, around: np.ndarray,
                       points: np.ndarray, thickness: float, reach: float,
                       depth: float, nearest: np.ndarray | None = None) -> np.ndarray:
    """(n, 3) push of the foil's triangles out past every point that lies on or outside them.

    Each point near the foil checks the faces around its nearest foil vertex; where its projection
    falls inside a face and it sits less than ``thickness`` behind it, that face's free corners move
    out along the face normal, shared by barycentric weight, so the face clears the point. Only
    shallow misses (at most ``depth``) are mended: a point far outside its face is on another sheet
    (seen through a hole in the cloud), and pushing there would fold the foil. ``nearest`` gives
    each point's nearest foil vertex if known (else a k-d tree finds it).
    """
    n = len(x)
    if nearest is None:
        dist, nearest = parallel.step_tree(x).query(points, k=1, distance_upper_bound=reach,
                                         workers=parallel.workers(len(points)))
    else:   # each point's nearest vertex, as the enclosure guard last found it
        dist = norms(x[nearest] - points)
        dist[dist > reach] = np.inf
    near = np.flatnonzero(np.isfinite(dist))
    if not len(near):
        return np.zeros_like(x)
    # Per-face data once, then three dot products per point-face pair.
    frames = FaceFrames(x, topo.faces)
    twice_area = cross(frames.rows[AB].T, frames.rows[AC].T)
    double_area = norms(twice_area)
    unit = twice_area / np.maximum(double_area, 1e-300)[:, None]
    # Each point's push reads only its own row: large batches in slices on the threads.
    def pushes(rows):
        ids = near[rows]
        return _face_pushes(points[ids], around[nearest[ids]], frames, unit, double_area,
                            thickness, depth)
    face, weights, amount = parallel.in_slices(pushes, len(near))
    if not len(face):
        return np.zeros_like(x)
    corners = topo.faces[face]                                      # (h, 3)
    weights = weights * free[corners]
    norm2 = np.maximum((weights ** 2).sum(axis=1), 1e-12)
    scale = (amount / norm2)[:, None] * weights                     # (h, 3) per corner
    direction = unit[face]                                          # (h, 3)
    moves = (scale[:, :, None] * direction[:, None, :]).reshape(-1, 3)   # per corner
    return _scatter_mean(n, (corners.ravel(), (weights > 0).ravel().astype(float), moves))


def _face_pushes(p, cand, frames, unit, double_area, thickness, depth):
    """The points ``p`` (q, 3) that sit on or shallowly outside one of their candidate faces
    ``cand`` (q, d), -1 padded: that face, the projection's barycentric weights (clipped to the
    face) and how far the face must move out."""
    valid = cand >= 0
    fid = np.where(valid, cand, 0)
    rows, ap, d1, d2, _ = frames.around(p, fid)
    height = dot3(np.take(unit.T, fid, axis=1), ap)
    e, fg, g, inv = rows[E], rows[F], rows[G], rows[INV]
    # Barycentric coordinates of the projection onto each face's plane (NaN on degenerate faces,
    # which the area test below leaves out).
    with np.errstate(invalid="ignore"):
        wb = (g * d1 - fg * d2) * inv
        wc = (e * d2 - fg * d1) * inv
    wa = 1.0 - wb - wc
    inside = valid & (wa >= -1e-9) & (wb >= -1e-9) & (wc >= -1e-9) & (double_area[fid] > 0)
    violation = np.where(inside, height + thickness, -np.inf)
    best = violation.argmax(axis=1)
    rows = np.arange(len(p))
    amount = violation[rows, best]
    hit = (amount > 0) & (amount <= depth)
    rows, best, amount = rows[hit], best[hit], amount[hit]
    weights = np.stack([wa[rows, best], wb[rows, best], wc[rows, best]], axis=1)
    return fid[rows, best], np.clip(weights, 0.0, 1.0), amount
