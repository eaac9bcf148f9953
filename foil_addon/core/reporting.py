"""What a run reports: the statistics of each recorded frame, the float32 check of the final foil
and the ``WrapResult``. A part of ``FoilSimulation`` (its base class), kept apart so that
``simulation.py`` reads as the step. Tests: tests/core/test_wrap.py, tests/core/test_float32.py.
"""

from __future__ import annotations

import numpy as np

from . import budget
from .geometry import float32
from .geometry.mesh import edge_lengths, enclosed_volume
from .geometry.quality import smallest_angle
from .model import forces
from .result import WrapResult


class Reporting:
    """Frame statistics and the result, from the simulation's state, level and recorder."""

    def _record(self, force: bool = False) -> None:
        st, lvl, rec = self.state, self.level, self.recorder
        if not rec.due(st.iteration, st.stage, force):
            return
        lengths = edge_lengths(st.x, lvl.topo.edges)
        nearest = _least_per_row(lvl.topo.edge_incidence, lengths)
        rest = forces.rest_lengths(lengths, self.resolved.rest_length_ratio,
                                   self.resolved.tension_only)
        # The paper's energy (springs and uniform pressure work); the attraction has no potential.
        energy = (forces.spring_energy(st.x, lvl.topo, rest, self._edge_stiffness(rest),
                                       self.resolved.tension_only)
                  + lvl.pressure * enclosed_volume(st.x, lvl.topo.faces))
        scale = self.cloud.scale
        rec.add(st.stage, self.positions, {
            "iteration": st.iteration, "level": self.level_index,
            "max_displacement": min(self._last_displacement, 1e300) * scale,
            "mean_nn_distance": float(nearest.mean()) * scale,
            "fixed_count": int(st.fixed.sum()),
            "min_angle": smallest_angle(st.x, lvl.topo.faces),
            "energy": energy})

    def float32_check(self) -> float32.Float32Check:
        """The final foil as Blender holds it (float32), tested exactly; once per iteration. The
        frames are left to ``float32.check``: at 20k points it takes minutes."""
        if self._float32 is None or self._float32[0] != self.iteration:
            self._float32 = (self.iteration, float32.check(self.positions, self.faces))
        return self._float32[1]

    def result(self) -> WrapResult:
        """The foil now and every recorded frame expressed on the current topology."""
        st, rec = self.state, self.recorder
        in_float32 = self.float32_check() if self.done else None
        return WrapResult(
            vertices=self.positions, faces=self.level.topo.faces.copy(),
            frames=rec.frames_on(st.stage, len(st.x)), fixed=st.fixed.copy(),
            stats={k: np.asarray(v) for k, v in rec.stats.items()},
            converged=self.converged, iterations=self.iteration,
            message=" ".join(filter(None, [self.message or "running",
                                           in_float32.describe(0) if in_float32 else "",
                                           budget.fitted_note(self.params, self.memory)])),
            valid_in_float32=None if in_float32 is None else in_float32.valid,
            radius_of_effectiveness=self.radius_of_effectiveness * self.cloud.scale,
            params=self.resolved.in_cloud_units(self.params, self.cloud.scale),
            snapped_point=self.cloud.to_input_rows(st.snapped_point),
            unguarded=self.cloud.over_input_rows(self.containment.lost),
            collapses=self.collapses, edge_flips=self.flips)


def _least_per_row(incidence, values: np.ndarray) -> np.ndarray:
    """(n,) the least of ``values`` (one per column) over each row's columns of a sparse matrix,
    inf for an empty row: each vertex's shortest edge, in one gather (``np.minimum.at`` over
    the edges' two ends took five times as long).
    Test: test_wrap.py::test_the_last_frame_s_statistics_measure_it."""
    starts, counts = incidence.indptr[:-1], np.diff(incidence.indptr)
    out = np.full(len(counts), np.inf)
    rows = np.flatnonzero(counts)
    if len(rows):
        out[rows] = np.minimum.reduceat(values[incidence.indices], starts[rows])
    return out
