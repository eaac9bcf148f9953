"""Triangle-mesh building blocks shared by the simulation: edges, incidence, normals, subdivision.

Everything is vectorised over faces or edges; scatter-adds go through precomputed sparse matrices
(``np.add.at`` on (n, 3) arrays takes a slow path).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from . import parallel
from .topology import unique_edges
from .vectors import cross, norms


@dataclass(frozen=True)
class Topology:
    """Static connectivity of one level of the foil, with the sparse operators the forces use."""

    faces: np.ndarray            # (m, 3) int64
    edges: np.ndarray            # (e, 2) int64, sorted pairs
    n_vertices: int
    edge_incidence: sp.csr_matrix  # (n, e): +1 at edge start, -1 at edge end
    face_scatter: sp.csr_matrix    # (n, m): 1 where the vertex is a corner of the face
    adjacency: sp.csr_matrix       # (n, n): 1 for every edge, both directions
    degree: np.ndarray             # (n,) number of neighbours

    @classmethod
    def from_faces(cls, faces: np.ndarray, n_vertices: int) -> "Topology":
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        edges = unique_edges(faces)[0]
        e = len(edges)
        rows = np.concatenate([edges[:, 0], edges[:, 1]])
        cols = np.concatenate([np.arange(e), np.arange(e)])
        vals = np.concatenate([np.ones(e), -np.ones(e)])
        incidence = sp.csr_matrix((vals, (rows, cols)), shape=(n_vertices, e))
        m = len(faces)
        face_scatter = sp.csr_matrix(
            (np.ones(3 * m), (faces.ravel(), np.repeat(np.arange(m), 3))), shape=(n_vertices, m))
        adjacency = sp.csr_matrix(
            (np.ones(2 * e), (rows, np.concatenate([edges[:, 1], edges[:, 0]]))),
            shape=(n_vertices, n_vertices))
        degree = np.asarray(adjacency.sum(axis=1)).ravel()
        return cls(faces, edges, n_vertices, incidence, face_scatter, adjacency, degree)


def row_table(matrix: sp.csr_matrix, fill) -> np.ndarray:
    """(n, d) the column indices of each row of a sparse matrix, padded with ``fill`` (a scalar or
    one value per row) to the longest row: a gather-friendly form of "faces around each vertex"."""
    matrix = matrix.tocsr()
    n = matrix.shape[0]
    counts = np.diff(matrix.indptr)
    table = np.empty((n, int(counts.max())), dtype=np.int64)
    table[:] = np.broadcast_to(np.asarray(fill, dtype=np.int64).reshape(-1, 1), (n, 1))
    row = np.repeat(np.arange(n), counts)
    table[row, np.arange(len(matrix.indices)) - np.repeat(matrix.indptr[:-1], counts)] = matrix.indices
    return table


def vertex_faces(topo: Topology) -> np.ndarray:
    """(n, d) faces around each vertex, padded with -1 (d = the largest valence)."""
    return row_table(topo.face_scatter, -1)


def face_edge_index(topo: Topology) -> np.ndarray:
    """(m, 3) index into ``topo.edges`` of the edges ab, bc, ca of every face."""
    n = topo.n_vertices
    key = topo.edges[:, 0] * n + topo.edges[:, 1]
    f = topo.faces
    out = np.empty_like(f)
    for side, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        lo, hi = np.minimum(f[:, i], f[:, j]), np.maximum(f[:, i], f[:, j])
        out[:, side] = np.searchsorted(key, lo * n + hi)
    return out



def edge_face_pairs(face_edges: np.ndarray, n_edges: int) -> np.ndarray:
    """(e, 2) the two faces on each edge of a closed mesh (from ``face_edge_index``)."""
    order = np.argsort(face_edges.ravel(), kind="stable")
    return (order // 3).reshape(n_edges, 2)


def face_normals_areas(x: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals (m, 3) and areas (m,) of the faces (counter-clockwise = outward); a
    large mesh's in slices on the threads (``parallel.in_slices``)."""
    return parallel.in_slices(lambda rows: _normals_areas(x, faces[rows]), len(faces))


def _twice_areas(x, faces):
    """Each face's normal scaled by twice its area."""
    a, b, c = x[faces[:, 0]], x[faces[:, 1]], x[faces[:, 2]]
    return cross(b - a, c - a)


def _unit_rows(v):
    return v / np.maximum(norms(v), 1e-300)[:, None]


def _normals_areas(x, faces):
    twice_area = _twice_areas(x, faces)
    double_area = norms(twice_area)
    normals = twice_area / np.maximum(double_area, 1e-300)[:, None]
    return normals, 0.5 * double_area


def vertex_normals(x: np.ndarray, topo: Topology) -> np.ndarray:
    """Area-weighted unit vertex normals."""
    return _unit_rows(topo.face_scatter @ _twice_areas(x, topo.faces))


def face_and_vertex_normals(x: np.ndarray, topo: Topology) -> tuple[np.ndarray, np.ndarray]:
    """``face_normals_areas``'s normals and ``vertex_normals``, the same values from one cross
    product (the enclosure guard wants both at every test)."""
    twice_area = _twice_areas(x, topo.faces)
    return _unit_rows(twice_area), _unit_rows(topo.face_scatter @ twice_area)


def edge_lengths(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    return norms(x[edges[:, 1]] - x[edges[:, 0]])


def enclosed_volume(x: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume (positive for an outward-oriented closed mesh)."""
    a, b, c = x[faces[:, 0]], x[faces[:, 1]], x[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, cross(b, c)).sum() / 6.0)


def orient_outward(x: np.ndarray, faces: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Flip faces of a star-shaped (about ``centre``) mesh so their normals point away from it."""
    normals, _ = face_normals_areas(x, faces)
    outward = np.einsum("ij,ij->i", normals, x[faces].mean(axis=1) - centre) > 0
    fixed = faces.copy()
    fixed[~outward] = fixed[~outward][:, [0, 2, 1]]
    return fixed


def subdivide_midpoint(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, sp.csr_matrix]:
    """Split every triangle into four through its edge midpoints.

    Returns the new faces and the sparse prolongation ``P`` with ``x_fine = P @ x_coarse``. Because
    midpoint subdivision is linear, ``P`` maps every earlier state exactly onto the refined topology,
    which is how the whole recorded history ends up on the final mesh.
    """
    edges = unique_edges(faces)[0]
    e = len(edges)
    key = edges[:, 0] * n_vertices + edges[:, 1]
    order = np.argsort(key)
    sorted_keys = key[order]

    def midpoint_index(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        pos = np.searchsorted(sorted_keys, lo * n_vertices + hi)
        return n_vertices + order[pos]

    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    ab, bc, ca = midpoint_index(a, b), midpoint_index(b, c), midpoint_index(c, a)
    new_faces = np.concatenate([
        np.stack([a, ab, ca], axis=1),
        np.stack([ab, b, bc], axis=1),
        np.stack([ca, bc, c], axis=1),
        np.stack([ab, bc, ca], axis=1),
    ])
    rows = np.concatenate([np.arange(n_vertices), n_vertices + np.arange(e), n_vertices + np.arange(e)])
    cols = np.concatenate([np.arange(n_vertices), edges[:, 0], edges[:, 1]])
    vals = np.concatenate([np.ones(n_vertices), np.full(2 * e, 0.5)])
    prolong = sp.csr_matrix((vals, (rows, cols)), shape=(n_vertices + e, n_vertices))
    return new_faces, prolong


def row_columns(matrix: sp.csr_matrix) -> np.ndarray:
    """(rows, w) column indices of each row's stored entries, -1 padded (w at least 3): for a
    product of prolongations, the coarse vertices each fine vertex is made of."""
    matrix = sp.csr_matrix(matrix)
    counts = np.diff(matrix.indptr)
    column = np.arange(matrix.nnz) - np.repeat(matrix.indptr[:-1], counts)
    out = np.full((matrix.shape[0], max(3, int(counts.max(initial=0)))), -1, dtype=np.int64)
    out[np.repeat(np.arange(matrix.shape[0]), counts), column] = matrix.indices
    return out
