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


def fold_guard(x_old: np.ndarray, x: np.ndarray, faces: np.ndarray,
               edge_faces: np.ndarray) -> np.ndarray:
    """Put back (in place) the vertices of faces this step folds; returns the (n,) reverted mask."""
    n_old, _ = face_normals_areas(x_old, faces)
    cos_old = np.einsum("ij,ij->i", n_old[edge_faces[:, 0]], n_old[edge_faces[:, 1]])
    reverted = np.zeros(len(x), dtype=bool)
    for _ in range(FOLD_ROUNDS):
        n_new, area = face_normals_areas(x, faces)
        cos_new = np.einsum("ij,ij->i", n_new[edge_faces[:, 0]], n_new[edge_faces[:, 1]])
        creased = (cos_new < FOLD_COS) & (cos_new < cos_old - 1e-9)
        turned = (np.einsum("ij,ij->i", n_old, n_new) < 0) | (area <= 0)
        bad_faces = np.union1d(edge_faces[creased].ravel(), np.flatnonzero(turned))
        if len(bad_faces) == 0:
            break
        corners = np.unique(faces[bad_faces].ravel())
        x[corners] = x_old[corners]
        reverted[corners] = True
    return reverted
