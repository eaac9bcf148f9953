"""Keep every cloud point inside the foil: enclosure as an invariant, not a hope.

The initial sphere encloses the whole cloud. Contact forces keep the foil outside the points most of
the time, but a triangle larger than the point spacing can still sweep over a point (on a sharp
edge, a thin part, a coarse level). So every step is guarded: each point near the foil is tested
against the moved foil, and where a point that was inside would end outside, the corners of the
face it would leave through keep their old positions (a few rounds, then the whole step is undone).
The state before the step enclosed the point, so this always terminates with every point inside.

Inside or outside comes from ``depths.signed_depths`` (the signed distance to the closest feature
of the faces around the point's nearest foil vertex). Where another sheet of foil is about as near
(a vertex hardly farther that is not a neighbour), the faces around it are searched too. Points
deeper than the foil has moved since their last test cannot have left and are not tested again;
while a level floats, a point near a representative deep enough is read from its test (``cover``).
"""

from __future__ import annotations

import numpy as np

from ..geometry import parallel
from ..geometry.closest import FaceFrames
from ..geometry.distance import point_mesh_distance
from ..geometry.mesh import (Topology, edge_face_pairs, edge_lengths, face_and_vertex_normals,
                             face_edge_index, row_table)
from ..geometry.vectors import dot, norms
from . import depths
from .cover import COVER_EDGES, Cover, cube_cover
from .depths import Depths, signed_depths, wide_fans

GUARD_ROUNDS = 5    # stages of putting faces back (per point) before the whole step is undone
MAX_GUARD_ROUNDS = 10  # rounds of tests in one guard, whatever the stages
LOST_ALLOWANCES = 10 # a survey gives up on points farther outside than this many allowances
DEEP_EDGES = 2.0    # deeper than this many foil edges, any part of the foil may reach a point
GIVE_UP = 3         # whole steps undone in a row before the points to blame are let go
SHEET_CANDIDATES = 6   # nearest foil vertices looked at for a second sheet (a foil has >= 12)
SHEET_SLACK = 0.5      # foil edges: how much farther than the nearest a second sheet's vertex may be
FOLDED_FAN_COS = 0.3   # a vertex with a face this far off its normal (~73 degrees) folds over
ONE_PASS_PADDING = 6000  # padded candidate slots a one-pass search of narrow and ordinary fans
                         # may add (~50 ns each) before a second pass's ~100 calls cost less


def neighbour_table(topo: Topology) -> np.ndarray:
    """(n, 1 + d) each vertex followed by its neighbours, padded with the vertex itself."""
    own = np.arange(topo.n_vertices)
    return np.hstack([own[:, None], row_table(topo.adjacency, own)])


class Containment:
    """Per-point bookkeeping of the invariant; ``guard`` repairs a proposed step in place.

    Each point remembers its nearest foil vertex (from a k-d tree at its last test) and
    its depth at its last test. It is tested again once the foil within two rings of that vertex
    may have travelled as far as the depth: ``travel`` sums every vertex's displacements. A point
    deeper than DEEP_EDGES foil edges is also tested once any vertex may have travelled that far
    (``sweep`` sums the largest displacement of each step): so deep, a part of the foil other than
    that vertex's rings may be the one that reaches it.
    """

    def __init__(self, points: np.ndarray, allowance: float):
        self.points = points
        self.allowance = allowance          # how far outside still counts as on the surface
        n = len(points)
        self.depth = np.zeros(n)            # signed distance at the last test
        self.stamp = np.zeros(n)            # least travel near the point at its last test
        self.nearest = np.zeros(n, dtype=np.int64)
        self.lost = np.zeros(n, dtype=bool)  # found outside at a survey: not guarded
        self.level = None
        self.ring = None
        self.ring_columns = None            # the ring table transposed, (1 + d, n)
        self.travel = None
        self.sweep = 0.0                    # sum over steps of the largest vertex displacement
        self.sweep_stamp = np.zeros(n)      # sweep at each point's last test
        self.deep = np.inf                  # depth beyond which the sweep also calls a test
        self.edge = 0.0                     # the level's mean foil edge at its start
        self.undone = False                 # the last guard had to undo its whole step
        self.undone_streak = 0
        self.cover: Cover | None = None     # representatives answering for their neighbours

    def enter_level(self, topo: Topology, around: np.ndarray, x: np.ndarray) -> None:
        """A new topology for the foil ``x``: every point is tested again. The depths on record
        may date from long before (a point far inside is not tested while the foil travels
        towards it), and the travel that would have called for their test starts over here."""
        self.set_topology(topo, around, x)
        self.survey(x)

    def set_topology(self, topo: Topology, around: np.ndarray, x: np.ndarray) -> None:
        """The tables of a new topology for the foil ``x``, without the survey that makes the
        records follow it: until ``survey`` only ``outside_among`` may be asked."""
        face_edges = face_edge_index(topo)
        edge_faces = edge_face_pairs(face_edges, len(topo.edges))
        self.level = (topo, around, face_edges, edge_faces)
        self.candidates = wide_fans(topo, around, face_edges, edge_faces)
        # Both candidate tables as one (the fans, padded to the wide width, then the wide fans):
        # points starting from narrow and ordinary fans are searched in one pass.
        fans = np.full_like(self.candidates, -1)
        fans[:, :around.shape[1]] = around
        self.tables = np.concatenate([fans, self.candidates])
        self.narrow = topo.degree < depths.NARROW_FAN
        self.ring = neighbour_table(topo)
        # Reductions over each vertex's ring run across the rows of the transposed table: over
        # the short axis of (n, 1 + d) NumPy took 4-5 times as long (18k vertices: 0.2 against
        # 0.9 ms).
        self.ring_columns = np.ascontiguousarray(self.ring.T)
        self.travel = np.zeros(topo.n_vertices)
        self.edge = float(edge_lengths(x, topo.edges).mean())
        self.deep = DEEP_EDGES * self.edge

    def use_cover(self, on: bool) -> None:
        """Let a guard read the depth of points near a representative from its test (the level
        floats, ``cover.py``), or test every point itself. The verdicts are the same either way:
        a point read from its representative lies deep inside
        (test_cover.py::test_a_floating_level_moves_the_same_with_and_without_the_cover)."""
        self.cover = cube_cover(self.points, COVER_EDGES * self.edge) if on else None

    def _reach(self, values: np.ndarray, reduce) -> np.ndarray:
        """``reduce`` of per-vertex ``values`` over the ring each vertex's points are judged on:
        one ring, two around a narrow fan (its candidates include the faces across its rim)."""
        ring = reduce(values[self.ring_columns], axis=0)
        return np.where(self.narrow, reduce(ring[self.ring_columns], axis=0), ring)

    def _near(self, values: np.ndarray, reduce) -> np.ndarray:
        """``reduce`` (np.max or np.min) of per-vertex ``values`` over each vertex's two rings."""
        return reduce(reduce(values[self.ring_columns], axis=0)[self.ring_columns], axis=0)

    def _may_reach(self, travel: np.ndarray, step: float) -> np.ndarray:
        """(q,) the points the foil may have come within the allowance of since their last test,
        had each vertex travelled ``travel`` in all and the foil's largest move this step been
        ``step``; every other point is still deeper than the allowance."""
        reach = self._near(travel, np.max)[self.nearest] - self.stamp
        near = self.depth - reach <= self.allowance
        swept = self.sweep + step - self.sweep_stamp
        return near | ((self.depth > self.deep) & (self.depth - swept <= self.allowance))

    def outside_among(self, x: np.ndarray, ids: np.ndarray) -> int:
        """How many of the points ``ids`` lie outside the foil ``x`` beyond the allowance, read
        as a survey reads them, on the current topology. The records are left as they were, but
        for the nearest vertices of ``ids``: a ``survey`` must follow before the next guard."""
        return int(np.count_nonzero(self._survey_depths(x, ids) < -self.allowance))

    def survey(self, x: np.ndarray) -> None:
        """Test every point against the foil ``x`` (at the start of each level and after a rollback).

        A point found clearly outside here is lost: no state to go back to encloses it, so it is no
        longer guarded (the foil would otherwise freeze around it). One a hair outside is held
        where it is.
        """
        self.depth = self._survey_depths(x, np.arange(len(self.points)))
        self.stamp = self._near(self.travel, np.min)[self.nearest]
        self.sweep_stamp[:] = self.sweep
        self.lost = self.depth < -LOST_ALLOWANCES * self.allowance

    def _survey_depths(self, x, ids):
        """Depths of points ``ids`` as a survey reads them (sets their nearest vertex too): the
        local test, then ``_recheck`` for those it finds clearly outside."""
        depth = self._test(x, ids).depth
        out = np.flatnonzero(depth < -LOST_ALLOWANCES * self.allowance)
        if len(out):
            depth[out] = self._recheck(x, ids[out]).depth
        return depth

    def _recheck(self, x, ids):
        """``_test`` started from the closest face over the whole foil (exact), for points the
        local search found clearly outside: where two sheets of foil are within an edge the
        nearest vertex can lie on the other sheet, and the faces around it give the wrong side
        (a point 5e-5 from the foil was once read as 1.6e-3 outside, and lost)."""
        p, faces = self.points[ids], self.level[0].faces
        _, face = point_mesh_distance(x, faces, p, return_face=True)
        corners = faces[face]
        gaps = norms(x[corners] - p[:, None, :])
        start = corners[np.arange(len(ids)), np.argmin(gaps, axis=1)]
        found = self._depths(x, p, start)
        self.nearest[ids] = start
        return found

    def _depths(self, x, points, starts, frames=None):
        """``signed_depths`` from the vertices ``starts``: over their fans, or over ``wide_fans``
        where a start's fan is narrow (only those points pay for the wider search). Few points
        are searched in one pass over both tables (padding the fans to the wide width costs
        less than a second pass's calls), many in two; the same results either way.
        ``frames``: ``FaceFrames(x, faces)``, if the caller has it."""
        frames = FaceFrames(x, self.level[0].faces) if frames is None else frames
        narrow = self.narrow[starts]
        if not narrow.any():
            return signed_depths(x, *self.level, points, starts, frames=frames)
        pad = self.candidates.shape[1] - self.level[1].shape[1]
        if len(points) * pad <= ONE_PASS_PADDING:
            return signed_depths(x, *self.level, points, starts, self.tables, frames,
                                 table_row=np.where(narrow, len(self.narrow), 0))
        depth, face = np.empty(len(points)), np.empty(len(points), dtype=np.int64)
        for rows, candidates in ((~narrow, None), (narrow, self.candidates)):
            found = signed_depths(x, *self.level, points[rows], starts[rows], candidates, frames)
            depth[rows], face[rows] = found
        return Depths(depth, face)

    def _test(self, x, ids, folded=None):
        """Signed depths of points ``ids`` and their closest faces; updates their nearest vertex.
        ``folded``: ``_folded_fans(x)``, if known (a guard computes it once for its rounds).

        The nearest vertex comes from a k-d tree every time: a walk along the mesh from the last
        one is cheaper but stops on the wrong sheet where two sheets of foil are within an edge,
        and a point judged there can leave unseen. For the same reason a second sheet's faces are
        searched too where one is about as near (``_second_sheet``); the closer feature decides.
        """
        p = self.points[ids]
        tree = parallel.step_tree(x)
        folded = self._folded_fans(x) if folded is None else folded
        frames = FaceFrames(x, self.level[0].faces)
        # A large batch in slices on several threads (each point's test reads only its row, so
        # the results are the same to the last bit); the queries then take one thread each.
        workers = 1 if len(p) >= parallel.BATCH_FROM else parallel.workers(len(p))
        depth, face, v = parallel.in_slices(
            lambda rows: self._test_rows(x, p[rows], tree, folded, frames, workers), len(p))
        self.nearest[ids] = v
        return Depths(depth, face)

    def _test_covered(self, x, ids, folded):
        """``_test`` of points ``ids``. With a cover, the representatives are tested first; a
        point whose representative's depth, less their distance, is more than the allowance
        takes that bound as its depth (and the representative's nearest vertex and face)
        untested: a record on the safe side, and nothing a guard puts back for. The records of
        representatives that are not among ``ids`` stay as they were."""
        if self.cover is None:
            return self._test(x, ids, folded)
        rep = self.cover.rep[ids]
        own = rep == ids
        asked = np.union1d(ids[own], rep[~own])
        extra = np.setdiff1d(asked, ids[own], assume_unique=True)
        kept = self.nearest[extra]
        first = self._test(x, asked, folded)
        at = np.searchsorted(asked, rep)
        depth, face = first.depth[at], first.face[at]       # copies, one row per point of ids
        nearest = self.nearest[rep]
        self.nearest[extra] = kept
        others = np.flatnonzero(~own)
        depth[others] -= self.cover.gap[ids[others]]
        self.nearest[ids[others]] = nearest[others]
        alone = others[depth[others] <= self.allowance]
        if len(alone):
            found = self._test(x, ids[alone], folded)
            depth[alone], face[alone] = found.depth, found.face
        return Depths(depth, face)

    def _test_rows(self, x, p, tree, folded, frames, workers):
        """``_test`` of the points ``p``: their depths, closest faces and nearest vertices."""
        gap, near = tree.query(p, k=SHEET_CANDIDATES, workers=workers)
        v = near[:, 0]
        rows, second = self._second_sheet(v, gap, near, folded)
        found = self._depths(x, np.concatenate([p, p[rows]]),
                             np.concatenate([v, second]), frames)    # one pass for both sheets
        n = len(p)
        depth, face = found.depth[:n], found.face[:n]
        closer = np.abs(found.depth[n:]) < np.abs(depth[rows])
        take = rows[closer]
        depth[take], face[take] = found.depth[n:][closer], found.face[n:][closer]
        v[take] = second[closer]
        return depth, face, v

    def _second_sheet(self, v, gap, near, folded):
        """Points whose nearest vertices include one of another sheet, and that vertex.

        Where two sheets of foil are within an edge, the nearest vertex can lie on the sheet the
        point is not closest to, and the faces around it give the wrong side (the 2k Suzanne lost a
        point that way once ``attraction`` pressed the foil harder onto the cloud). A vertex among
        the nearest that is neither ``v`` nor its neighbour, and hardly farther, marks the other
        sheet. Where the foil folds over at ``v`` or at the second nearest vertex (a sharp ridge
        or tent), the folded part undercuts ``v``'s faces: failing another sheet, the second
        nearest vertex is searched there even as ``v``'s neighbour (a sparse star prism lost a
        point beneath such a ridge once ``folds`` allowed creases of 134 degrees).
        """
        others = near[:, 1:]
        close = gap[:, 1:] <= gap[:, :1] + SHEET_SLACK * self.edge
        candidate = close & (self.ring[v][:, None, :] != others[:, :, None]).all(axis=2)
        candidate[:, 0] |= (~candidate.any(axis=1) & close[:, 0]
                            & (folded[v] | folded[others[:, 0]]))
        rows = np.flatnonzero(candidate.any(axis=1))
        return rows, others[rows, np.argmax(candidate[rows], axis=1)]

    def _folded_fans(self, x):
        """(n,) vertices with a face more than FOLDED_FAN_COS off their normal (each face is
        compared at its three corners)."""
        topo = self.level[0]
        normals, at_vertex = face_and_vertex_normals(x, topo)
        folded = np.zeros(topo.n_vertices, dtype=bool)
        for k in range(3):
            corner = topo.faces[:, k]
            folded[corner[dot(normals, at_vertex[corner]) < FOLDED_FAN_COS]] = True
        return folded

    def guard(self, x_old: np.ndarray, x: np.ndarray, skip: np.ndarray,
              changed: np.ndarray | None = None) -> np.ndarray:
        """Undo the parts of the step ``x_old -> x`` (in place) that would leave a point outside.

        The corners of the face a point would leave through take half their step, then keep their
        old positions, then more rings around them (GUARD_ROUNDS stages, counted per point); if a
        point is still outside after that, the whole step is undone (``undone``). ``skip`` marks
        points exempt (those a vertex is snapped to). ``changed`` (a vertex mask) asks again after
        a first guard of the same step: only the points next to those vertices are tested.
        Returns the (n,) bool mask of vertices put back.
        """
        topo = self.level[0]
        back = np.zeros(len(x), dtype=bool)
        self.undone = False
        if changed is None:
            step = norms(x - x_old)
            near = self._may_reach(self.travel + step, float(step.max(initial=0.0)))
        else:
            near = self._reach(changed, np.any)[self.nearest]
        due = np.flatnonzero(near & ~self.lost & ~skip)
        before = self._near(self.travel, np.min)   # conservative stamp: this step counts again
        # A point may end a step a hair outside (under the allowance, or when putting faces back
        # could not help); it must not go any further out.
        limit = np.minimum(-self.allowance, self.depth[due])
        depth_before = self.depth[due]
        # Each due point's margin over its limit: its depth at its last test, less how far the
        # vertices around it were put back since. A point is tested again only once that could
        # have used its margin up (a depth moves no more than the surface around it).
        margin = np.zeros(len(due))
        # Each point's repair escalates on its own: the first time it is found outside, the
        # corners of its face take half their step; then they keep their old positions; then
        # so do 1, 2, 3 rings around them. A point found outside only in a late round (after
        # vertices near it were put back) starts at the first stage like any other.
        strikes = np.zeros(len(due), dtype=np.int64)
        again = np.arange(len(due))
        folded = None    # from the step as proposed: put-backs only return towards x_old
        for _ in range(MAX_GUARD_ROUNDS):
            if len(again) == 0:
                bad = np.zeros(0, dtype=bool)
                break
            ids = due[again]
            folded = self._folded_fans(x) if folded is None else folded
            found = self._test_covered(x, ids, folded)
            self.stamp[ids] = before[self.nearest[ids]]
            self.sweep_stamp[ids] = self.sweep
            self.depth[ids] = found.depth
            margin[again] = found.depth - limit[again]
            bad = margin[again] < 0
            if not bad.any():
                break
            strikes[again[bad]] += 1
            stage = strikes[again[bad]]
            if stage.max() > GUARD_ROUNDS:
                break
            half = np.zeros(len(x), dtype=bool)
            whole = np.zeros(len(x), dtype=bool)
            for k in np.unique(stage):
                grow = np.zeros(len(x), dtype=bool)
                grow[topo.faces[found.face[bad][stage == k]].ravel()] = True
                for _ in range(k - 2):
                    grow = grow[self.ring_columns].any(axis=0)
                (half if k == 1 else whole)[grow] = True
            # Half a step first: the foil creeps up to the point instead of freezing where a
            # whole step would cross it (the same step would be proposed again and again).
            rows = np.flatnonzero(half | whole)
            share = np.where(whole[rows], 0.0, 0.5)[:, None]
            put_back = x_old[rows] + share * (x[rows] - x_old[rows])
            moved = np.zeros(len(x))
            moved[rows] = norms(x[rows] - put_back)
            x[rows] = put_back
            back |= moved > 0
            margin -= self._reach(moved, np.max)[self.nearest[due]]
            again = np.flatnonzero(margin < 0)
        if bad.any():      # still outside after every stage, or out of rounds
            x[:] = x_old
            back[:] = True
            self.depth[due] = depth_before
            self.undone = True
            self.undone_streak += 1
            if self.undone_streak >= GIVE_UP:    # the local test disagrees with itself
                self.lost[ids[bad]] = True
        else:
            self.undone_streak = 0
        if changed is None:    # a later guard of the step only puts vertices back: no travel
            moved = norms(x - x_old)
            self.travel += moved
            self.sweep += float(moved.max(initial=0.0))
        return back
