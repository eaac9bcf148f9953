"""The guards of one step together: folds, crossings and the enclosure of every cloud point.

Putting vertices back for one guard may upset another, so they alternate, and the enclosure guard
always has the last word: the state before the step was valid, so this ends with every point
inside. Tests: tests/core/test_folds.py, test_crossings.py, test_containment.py.
"""

from __future__ import annotations

import numpy as np

from ..constraints.contact import SAME_SHEET_COS
from ..geometry.mesh import face_normals_areas
from .containment import Containment
from .crossings import CLOSE_EDGES, close_face_pairs, crossing_guard
from .folds import FoldGuard

GUARD_PASSES = 3   # alternations of the sheet guards (folds, crossings) and the enclosure guard


def guard_step(level, containment: Containment, x_old: np.ndarray, x: np.ndarray,
               taken_before: np.ndarray, mean_edge: float, crowded: np.ndarray) -> np.ndarray:
    """Put back (in place) what the step ``x_old -> x`` must not do; returns the (n,) mask of the
    vertices put back. ``crowded`` (in place) gains the corners of facing sheets."""
    topo, edge_faces = level.topo, level.edge_faces
    around, radius = level.around, CLOSE_EDGES * mean_edge
    close = close_face_pairs(x, topo, around, radius, x_old, level.clearance)   # once a step
    mark_crowded(x, topo.faces, close, crowded)
    folds = FoldGuard(x_old, topo.faces, edge_faces)

    def sheet_guards(moved):
        """``moved``: the vertices put back since the last crossing test (None: all), the only
        ones whose faces can have come to cross."""
        folded = folds.guard(x)
        crossed = crossing_guard(x_old, x, topo, around, radius, close,
                                 None if moved is None else moved | folded, level.clearance)
        return folded | crossed

    reverted = sheet_guards(None)
    changed = None
    for _ in range(GUARD_PASSES):
        contained = containment.guard(x_old, x, taken_before, changed)
        reverted |= contained
        if not contained.any():
            break
        changed = sheet_guards(contained)
        if not changed.any():
            break
        reverted |= changed
    else:
        reverted |= containment.guard(x_old, x, taken_before, changed)
    return reverted


def mark_crowded(x: np.ndarray, faces: np.ndarray, close: np.ndarray, crowded: np.ndarray) -> None:
    """Mark the corners of close faces whose normals are more than 120 degrees apart: two sheets of
    foil facing each other, where a final edge flip could make some recorded frame cross itself."""
    pair_faces = faces[close]                                   # (k, 2, 3)
    normal = face_normals_areas(x, pair_faces.reshape(-1, 3))[0].reshape(-1, 2, 3)
    apart = np.einsum("ij,ij->i", normal[:, 0], normal[:, 1]) < -SAME_SHEET_COS
    crowded[pair_faces[apart].ravel()] = True
