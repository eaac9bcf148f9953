"""Keep the foil from folding over itself locally, step by step.

A fold starts where two neighbouring triangles close like a book: pressure, contact pushes and
vertices held back by the enclosure guard can all drive it. An exact self-intersection test every
few steps catches folds only after the fact (and costs a rollback), so every step is checked at
its creases: where the step makes two adjacent faces meet at a sharper angle than ``FOLD_COS``, or
turns a face over, the vertices of those faces keep their old positions.

The limit is a book nearly closed (about 134 degrees between the normals), not a sharp bend: the
foil must bend sharply for a moment where it drapes over a convex edge of the cloud, and with a
limit of about 100 degrees it froze there, leaving blisters along the edges from the coarsest
level on (docs/design.md, "A fold guard"). Faces that actually meet are the crossing guard's.
"""

from __future__ import annotations

import numpy as np

from ..geometry.mesh import face_normals_areas

FOLD_COS = -0.7     # adjacent face normals this far apart (a crease of ~134 degrees) are a fold
FOLD_ROUNDS = 3


class FoldGuard:
    """The fold guard of one step ``x_old -> x``, asked again as the other guards put vertices back.

    A face's verdict (turned over) and an edge's (creased) read only the normals of their own
    faces, so after a check only the faces with a corner that moved since, and the edges beside
    them, can change their answer: each check looks at those alone, and its put-backs are those of
    a check of the whole foil, to the last bit (tests/core/test_folds.py::
    test_checks_of_the_moved_faces_put_back_what_whole_checks_do).
    """

    def __init__(self, x_old: np.ndarray, faces: np.ndarray, edge_faces: np.ndarray):
        self.x_old, self.faces, self.edge_faces = x_old, faces, edge_faces
        self.n_old = face_normals_areas(x_old, faces)[0]
        self.cos_old = _cosines(self.n_old, edge_faces)
        self.at = None          # the positions the normals below are of (None: none yet)
        self.normals = np.empty_like(self.n_old)
        self.areas = np.empty(len(faces))
        self.pending = np.ones(len(faces), dtype=bool)   # faces not known to be fine at ``at``

    def guard(self, x: np.ndarray) -> np.ndarray:
        """Put back (in place) the vertices of faces this step folds; returns the (n,) mask."""
        reverted = np.zeros(len(x), dtype=bool)
        for _ in range(FOLD_ROUNDS):
            bad_faces = self._folded(x)
            if len(bad_faces) == 0:
                break
            corners = np.unique(self.faces[bad_faces].ravel())
            x[corners] = self.x_old[corners]
            reverted[corners] = True
        return reverted

    def _folded(self, x: np.ndarray) -> np.ndarray:
        """The faces turned over, or on an edge creased past FOLD_COS, at ``x``."""
        faces = self.faces
        if self.at is None:
            hit = np.arange(len(faces))
            self.at = x.copy()
        else:
            moved = (x != self.at).any(axis=1)
            hit = np.flatnonzero(moved[faces].any(axis=1))
            self.at[moved] = x[moved]
        if len(hit):
            self.normals[hit], self.areas[hit] = face_normals_areas(x, faces[hit])
            self.pending[hit] = True
        faces_in = np.flatnonzero(self.pending)
        edges = np.flatnonzero(self.pending[self.edge_faces].any(axis=1))
        cos_new = _cosines(self.normals, self.edge_faces[edges])
        creased = edges[(cos_new < FOLD_COS) & (cos_new < self.cos_old[edges] - 1e-9)]
        turned = ((np.einsum("ij,ij->i", self.n_old[faces_in], self.normals[faces_in]) < 0)
                  | (self.areas[faces_in] <= 0))
        bad = np.union1d(self.edge_faces[creased].ravel(), faces_in[turned])
        self.pending[:] = False
        self.pending[bad] = True
        return bad


def _cosines(normals: np.ndarray, edge_faces: np.ndarray) -> np.ndarray:
    """Cosine of the angle between the normals of each edge's two faces."""
    return np.einsum("ij,ij->i", normals[edge_faces[:, 0]], normals[edge_faces[:, 1]])


def fold_guard(x_old: np.ndarray, x: np.ndarray, faces: np.ndarray,
               edge_faces: np.ndarray) -> np.ndarray:
    """A step's guard asked once: ``FoldGuard(x_old, faces, edge_faces).guard(x)``."""
    return FoldGuard(x_old, faces, edge_faces).guard(x)
