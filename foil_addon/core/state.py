"""The one mutable state of a run: what a step changes, what a checkpoint keeps and what a topology
change maps. Everything else a step reads (the cloud, a level's tables, the parameters) is static.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp


@dataclass
class FoilState:
    """Positions and contacts of the foil at ``iteration`` on its ``stage``-th topology.

    ``crowded`` marks vertices that came near another sheet of foil at some step: a record of the
    run, so a rollback keeps the current marks (tests/core/test_flips.py shows what they guard).
    """

    x: np.ndarray               # (n, 3) positions, unit frame
    v: np.ndarray               # (n, 3) velocities
    fixed: np.ndarray           # (n,) snapped vertices, held in place
    snapped_point: np.ndarray   # (n,) the cloud point a fixed vertex holds, else -1
    taken: np.ndarray           # (points,) cloud points held by some vertex
    crowded: np.ndarray         # (n,) near another sheet of foil at some step
    iteration: int = 0
    stage: int = 0              # topology changes so far (subdivisions, splits, collapses)

    @classmethod
    def at_rest(cls, x: np.ndarray, n_points: int) -> "FoilState":
        n = len(x)
        return cls(x=x, v=np.zeros_like(x), fixed=np.zeros(n, dtype=bool),
                   snapped_point=np.full(n, -1, dtype=np.int64),
                   taken=np.zeros(n_points, dtype=bool), crowded=np.zeros(n, dtype=bool))

    def copy(self) -> "FoilState":
        return replace(self, x=self.x.copy(), v=self.v.copy(), fixed=self.fixed.copy(),
                       snapped_point=self.snapped_point.copy(), taken=self.taken.copy(),
                       crowded=self.crowded.copy())

    def rolled_back(self, checkpoint: "FoilState") -> "FoilState":
        """Back at ``checkpoint``'s positions and contacts, at rest; the iteration count and the
        crowd marks go on (tests/robustness/test_blowup.py)."""
        back = checkpoint.copy()
        back.v = np.zeros_like(back.x)
        back.iteration, back.crowded = self.iteration, self.crowded
        return back

    def mapped(self, op: sp.csr_matrix, source: np.ndarray) -> "FoilState":
        """The state on a new topology through the linear map ``op`` of a refinement or of
        collapses; ``source`` is each new vertex's id before (-1 for a new one, which is free)."""
        old = source >= 0
        return replace(self, x=op @ self.x, v=op @ self.v,
                       fixed=np.where(old, self.fixed[source], False),
                       snapped_point=np.where(old, self.snapped_point[source], -1),
                       crowded=(op @ self.crowded.astype(float)) > 0,   # and what lies between
                       stage=self.stage + 1)

    def let_go(self, vertices: np.ndarray) -> None:
        """Undo the snaps of ``vertices`` (a boolean mask): free them and their cloud points."""
        self.taken[self.snapped_point[vertices]] = False
        self.snapped_point[vertices] = -1
        self.fixed[vertices] = False
