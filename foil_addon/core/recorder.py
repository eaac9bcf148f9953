"""The run's history: recorded frames (float32, in cloud units), their per-iteration statistics,
and the maps of every topology change since, so any frame can be read on the current topology.

The collapses and flips check their changes against this history (``positions``, ``supports``), the
result's shape keys come from it, and a rollback truncates it. Tests: tests/robustness/test_budget.py
(thinning to the memory ceiling), tests/core/test_collapse.py (supports across collapses).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .geometry.mesh import row_columns
from .result import STAT_KEYS


class Recorder:
    def __init__(self, record_every: int, max_frames: int):
        self.stride = record_every
        self.max_frames = max_frames
        self.frames: list[tuple[int, np.ndarray]] = []   # (stage, (n_stage, 3) float32)
        self.stats: dict[str, list] = {key: [] for key in STAT_KEYS}
        self.prolongations: list[sp.csr_matrix] = []     # stage k's vertices -> stage k + 1's
        self.faithful_from = 0   # first stage whose frames the current topology traces exactly
                                 # (no collapse since: only subdivisions and splits)

    def due(self, iteration: int, stage: int, force: bool) -> bool:
        """Whether a frame is wanted now: every ``stride`` iterations or when forced, once."""
        if not force and iteration % self.stride != 0:
            return False
        return not (self.stats["iteration"] and self.stats["iteration"][-1] == iteration
                    and self.frames[-1][0] == stage)

    def add(self, stage: int, positions: np.ndarray, stats: dict) -> None:
        self.frames.append((stage, positions.astype(np.float32)))
        for key, value in stats.items():
            self.stats[key].append(value)
        if len(self.frames) > self.max_frames:
            self._thin()

    def _thin(self) -> None:
        """Keep every other frame (always the first and the last) and double the stride."""
        self._keep(list(range(0, len(self.frames) - 1, 2)) + [len(self.frames) - 1])
        self.stride *= 2

    def truncate(self, iteration: int) -> None:
        """Forget the frames recorded after ``iteration`` (a rollback to it)."""
        self._keep([k for k, it in enumerate(self.stats["iteration"]) if it <= iteration])

    def _keep(self, rows: list[int]) -> None:
        self.frames = [self.frames[k] for k in rows]
        for key in self.stats:
            self.stats[key] = [self.stats[key][k] for k in rows]

    # -- topology changes ------------------------------------------------------------------------
    def push_map(self, op: sp.csr_matrix) -> None:
        self.prolongations.append(op)

    def pop_map(self) -> None:
        """A topology change taken back before any frame was recorded on it."""
        self.prolongations.pop()

    # -- reading the frames on the current topology (stage ``stage``) ----------------------------
    def _picks(self, stage: int, n: int, ids: np.ndarray) -> dict[int, sp.csr_matrix]:
        """For each recorded stage, the sparse rows that give the current topology's vertices
        ``ids`` from that stage's vertices: the maps since, composed once from the last back."""
        recorded = {s for s, _ in self.frames}
        pick = sp.identity(n, format="csr")[ids]
        picks = {stage: pick} if stage in recorded else {}
        for s in range(stage - 1, min(recorded, default=stage) - 1, -1):
            pick = (pick @ self.prolongations[s]).tocsr()
            if s in recorded:
                picks[s] = pick
        return picks

    def positions(self, stage: int, n: int, ids: np.ndarray):
        """Positions of the current vertices ``ids`` in each recorded frame (exact)."""
        picks = self._picks(stage, n, ids)
        for s, frame in self.frames:
            yield picks[s] @ frame.astype(np.float64)

    def supports(self, stage: int, n: int, ids: np.ndarray) -> list[np.ndarray | None]:
        """For each recorded frame, the (u, w) vertices of its stage (-1 padded) that the vertices
        ``ids`` are midpoint combinations of (the frame's face they lie in: subdivisions and splits
        only cut faces), or None for frames of the current topology and for frames from before a
        collapse (a collapse moves the surface); one array per stage, shared by its frames."""
        supports = {s: None if s == stage or s < self.faithful_from else row_columns(pick)
                    for s, pick in self._picks(stage, n, ids).items()}
        return [supports[s] for s, _ in self.frames]

    def frames_on(self, stage: int, n: int) -> np.ndarray:
        """Every frame on the current topology, (frames, n, 3) float32."""
        out = np.empty((len(self.frames), n, 3), dtype=np.float32)
        for k, mapped in enumerate(self.positions(stage, n, np.arange(n))):
            out[k] = mapped
        return out
