"""The topology changes of a run, between steps: splits of stretched edges, collapses of fin
edges and the final edge flips. Each starts from a validated state and keeps it valid, in the
current foil and in every recorded frame, through the run's ``Recorder``.

A part of ``FoilSimulation`` (its base class), kept apart so that ``simulation.py`` reads as the
step. Tests: tests/core/test_refine.py, test_collapse.py, test_flips.py.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .constraints import contact
from .geometry.intersect import has_self_intersection
from .geometry.mesh import Topology, vertex_normals
from .model.levels import COARSE_SPLIT_ROUNDS, SPLIT_GROWTH, planned_vertices
from .remesh import collapse, flips, refine

COLLAPSE_PASSES = 2        # rounds of fin collapses at one checkpoint (each is an independent set)
COLLAPSE_LEVELS = 2        # the finest level and the one before collapse fins (where they form)
COARSE_COLLAPSE_UNTIL = 40  # iterations into a coarser level after which it collapses no more:
                           # later collapses kept the 20k bunny's second level from settling


class TopologyChanges:
    """Splits, collapses and flips on the simulation's state, level and recorder."""

    def _history(self, ids: np.ndarray):
        """Positions of the current vertices ``ids`` in each recorded frame."""
        return self.recorder.positions(self.state.stage, len(self.state.x), ids)

    def _supports(self, ids: np.ndarray) -> list:
        return self.recorder.supports(self.state.stage, len(self.state.x), ids)

    def _map_state(self, op: sp.csr_matrix, source: np.ndarray) -> None:
        """The state through the map of a topology change; the history gains the map."""
        self.recorder.push_map(op)
        self.state = self.state.mapped(op, source)

    def _refine_state(self, prolong: sp.csr_matrix) -> None:
        """The state on a refined topology whose new vertices (appended) are midpoints: a
        subdivision's or splits'."""
        n = len(self.state.x)
        self._map_state(prolong, np.concatenate([np.arange(n),
                                                 np.full(prolong.shape[0] - n, -1)]))

    def _enter_topology(self, faces: np.ndarray, topo: Topology | None = None) -> None:
        """The level's faces changed within it (splits, collapses): its tables, time step and
        the enclosure guard's tables follow; its records follow at the end of ``_remesh``."""
        lvl = self.level
        lvl.set_topology(topo or Topology.from_faces(faces, len(self.state.x)))
        lvl.retime(self.resolved)
        self.containment.set_topology(lvl.topo, lvl.around, self.state.x)

    def _remesh(self, mean_edge: float) -> bool:
        """Collapse fin edges, then split stretched ones (the fins' edges are not split: they
        would only collapse again). Whether the topology changed. One survey of every point
        then serves all of the checkpoint's changes (a survey of a 20k foil takes ~80 ms; each
        round of collapses is judged on the points around it alone)."""
        p, lvl = self.params, self.level
        fin = None
        collapsed = False
        if p.collapse_length:
            fin = contact.facing_vertices(self.state.x, vertex_normals(self.state.x, lvl.topo),
                                          lvl.topo, lvl.self_gap(mean_edge))
            if (self.level_index > self.plan.subdivisions - COLLAPSE_LEVELS
                    and (self.level_index == self.plan.subdivisions
                         or self.iteration - self.level_start <= COARSE_COLLAPSE_UNTIL)):
                collapsed, fin = self._collapse_fins(fin)
        split = bool(p.split_length) and self._split_long_edges(fin)
        if collapsed or split:
            self.containment.survey(self.state.x)
        return collapsed or split

    def _collapse_fins(self, fin: np.ndarray) -> tuple[bool, np.ndarray]:
        """Collapse the short edges of the fins (``collapse``) in a few rounds, each checked
        against the current foil and every recorded frame. A round that would let a point out is
        taken back: only the points around the round's collapses can have left, and they are
        tested before and after it. Returns whether any stayed, and the fin mask on the vertices
        that remain.
        Test: test_collapse.py::test_a_round_of_collapses_that_lets_a_point_out_is_taken_back."""
        lvl = self.level
        changed = False
        for _ in range(COLLAPSE_PASSES):
            st = self.state
            out = collapse.collapse_fin_edges(
                st.x, lvl.topo, fin, st.fixed, lvl.split_degree(self.resolved),
                self.params.collapse_length * lvl.foil_spacing, self._history, st.crowded)
            if out is None:
                break
            topo = lvl.topo
            obstacles = lvl.obstacles      # its real points are the cloud's, in the same frame
            near = obstacles.real_ids[collapse.points_in_boxes(
                obstacles.real_tree, *collapse.zone_boxes(st.x, topo.adjacency, out.merge,
                                                          2.0 * self.containment.allowance))]
            before = self.containment.outside_among(st.x, near)
            self._map_state(out.merge, out.kept)
            self._enter_topology(out.faces)
            if self.containment.outside_among(self.state.x, near) > before:
                self.recorder.pop_map()
                self.state = st
                self._enter_topology(topo.faces, topo)
                if not changed:        # else ``_remesh`` surveys the kept rounds' topology
                    self.containment.survey(st.x)
                break
            self.collapses += out.merge.shape[1] - out.merge.shape[0]
            self.recorder.faithful_from = self.state.stage
            self._window = [out.merge @ w for w in self._window]
            fin = fin[out.kept]
            changed = True
        if changed:
            self._checkpoint_now()
        return changed, fin

    def _split_long_edges(self, fin: np.ndarray | None) -> bool:
        """Split the level's stretched edges (``refine``), in up to COARSE_SPLIT_ROUNDS rounds on
        a coarse level: a round splits an edge only where it is the longest of both its faces,
        and the next level inherits each split four times over (the 20k clouds end closer with
        fewer final vertices per point: docs/design.md, "Stretched edges are split"). The
        foil's surface stays where it is, so the state just validated stays valid and the
        checkpoint moves onto the new topology. Whether any edge was split.
        Test: tests/core/test_refine.py::test_a_coarse_checkpoint_splits_in_rounds."""
        rounds = COARSE_SPLIT_ROUNDS if self.level_index < self.plan.subdivisions else 1
        split = False
        for _ in range(rounds):
            if not self._split_round(fin):
                break
            split = True
            if fin is not None:      # the midpoints are no fin's
                fin = np.concatenate([fin, np.zeros(len(self.state.x) - len(fin), dtype=bool)])
        return split

    def _split_round(self, fin: np.ndarray | None) -> bool:
        lvl = self.level
        room = int(SPLIT_GROWTH * planned_vertices(self.plan, self.level_index)) - len(self.state.x)
        split = refine.split_long_edges(self.state.x, lvl.topo.faces, lvl.topo.degree,
                                        self.params.split_length
                                        * max(lvl.foil_spacing, self.cloud.spacing),
                                        lvl.split_degree(self.resolved), room, fin)
        if split is None:
            return False
        faces, prolong = split
        self.splits += prolong.shape[0] - prolong.shape[1]
        self._refine_state(prolong)
        self._window = [prolong @ x for x in self._window]   # the drift test goes on across it
        self._enter_topology(faces)      # surveyed at the end of ``_remesh``
        self._checkpoint_now()
        return True

    def _flip_edges(self) -> None:
        """Trade the shared edges of triangle pairs that meet at a shallow angle where that raises
        the worst angles (``flips``); kept only if the foil is still free of self-intersection."""
        lvl, st = self.level, self.state
        near_crowd = st.crowded | ((lvl.topo.adjacency @ st.crowded.astype(float)) > 0)
        faces, made = flips.improve_by_flips(st.x, lvl.topo.faces, lvl.obstacles.real,
                                             lvl.obstacles.real_tree, self.containment.allowance,
                                             self._history, near_crowd, self._supports)
        if made == 0 or has_self_intersection(st.x, faces):
            return
        lvl.set_topology(Topology.from_faces(faces, len(st.x)))
        self.flips = made
