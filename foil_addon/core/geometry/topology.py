"""Combinatorial checks of a triangle mesh: closed, manifold, oriented, components, genus.

Everything is computed from sorted edge keys and one sparse corner graph, so a 200k-face mesh is
checked in well under a second and the simulation can afford it every iteration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


@dataclass(frozen=True)
class MeshTopology:
    """What ``edge_topology`` found. Vertex counts include only vertices some face uses."""

    n_vertices: int
    n_edges: int
    n_faces: int
    closed: bool
    """Every edge lies in exactly two faces (no boundary, no fins)."""
    edge_manifold: bool
    """No edge lies in more than two faces."""
    vertex_manifold: bool
    """The faces around each vertex form a single fan or cycle (no bowtie vertices)."""
    oriented: bool
    """No directed edge is used twice, so neighbouring faces agree on orientation."""
    components: int
    """Connected components of the vertex-edge graph."""
    euler: int
    """V - E + F."""
    genus: int | None
    """Total genus, for closed oriented manifolds only (else None)."""
    boundary_edges: int = 0
    nonmanifold_edges: int = 0
    nonmanifold_vertices: int = 0
    degenerate_faces: int = 0
    """Faces with a repeated vertex index; they make the mesh invalid."""

    @property
    def valid_closed_manifold(self) -> bool:
        return (self.closed and self.edge_manifold and self.vertex_manifold and self.oriented
                and self.degenerate_faces == 0 and self.n_faces > 0)


def _as_faces(F) -> np.ndarray:
    F = np.asarray(F)
    if F.size == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if F.ndim != 2 or F.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {F.shape}")
    if F.min() < 0:
        raise ValueError("faces must hold vertex indices >= 0")
    return F.astype(np.int64, copy=False)


def unique_edges(F) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undirected edges (e, 2) sorted, the edge id of each half-edge (3m,), and face counts (e,).

    Half-edge 3*f + k runs from F[f, k] to F[f, (k + 1) % 3].
    """
    F = _as_faces(F)
    src = F.reshape(-1)
    dst = F[:, [1, 2, 0]].reshape(-1)
    n = int(F.max()) + 1 if F.size else 1
    keys, inverse, counts = np.unique(np.minimum(src, dst) * n + np.maximum(src, dst),
                                      return_inverse=True, return_counts=True)
    return np.stack([keys // n, keys % n], axis=1), inverse.reshape(-1), counts


def edge_topology(F) -> MeshTopology:
    """Classify the mesh ``F`` (m, 3) without looking at positions."""
    F = _as_faces(F)
    m = len(F)
    if m == 0:
        return MeshTopology(0, 0, 0, False, True, True, True, 0, 0, None)
    src = F.reshape(-1)
    dst = F[:, [1, 2, 0]].reshape(-1)
    degenerate = int(np.count_nonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2])
                                      | (F[:, 2] == F[:, 0])))
    edges, edge_of, counts = unique_edges(F)
    n_edges = len(edges)
    used = np.unique(src)
    n_vertices = len(used)

    boundary = int(np.count_nonzero(counts == 1))
    nonmanifold = int(np.count_nonzero(counts > 2))
    # Oriented: each directed half-edge occurs once.
    n = int(F.max()) + 1
    n_directed = len(np.unique(src * n + dst))
    oriented = n_directed == 3 * m and nonmanifold == 0

    # Corner graph: corner 3f+k sits at vertex F[f, k]. Two faces across an edge link their corners
    # at both edge endpoints; a vertex is manifold when all its corners form one component.
    order = np.argsort(edge_of, kind="stable")
    e_sorted = edge_of[order]
    same = e_sorted[1:] == e_sorted[:-1]
    h1, h2 = order[:-1][same], order[1:][same]  # consecutive half-edges of the same edge
    corner_src = np.arange(3 * m).reshape(m, 3)
    corner_dst = corner_src[:, [1, 2, 0]].reshape(-1)
    corner_src = corner_src.reshape(-1)
    # At vertex src[h1]: h1's source corner; on h2 it is the source if h2 runs the same way.
    h2_same_dir = src[h2] == src[h1]
    a1, b1 = corner_src[h1], corner_dst[h1]
    a2 = np.where(h2_same_dir, corner_src[h2], corner_dst[h2])
    b2 = np.where(h2_same_dir, corner_dst[h2], corner_src[h2])
    rows = np.concatenate([a1, b1])
    cols = np.concatenate([a2, b2])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * m, 3 * m))
    _, corner_label = connected_components(graph, directed=False)
    fans = np.unique(src * (3 * m) + corner_label) // (3 * m)  # vertex of each distinct fan
    fans_per_vertex = np.bincount(np.searchsorted(used, fans), minlength=n_vertices)
    # A vertex on a non-manifold edge is non-manifold too.
    bad_vertex = fans_per_vertex != 1
    if nonmanifold:
        bad_vertex[np.searchsorted(used, edges[counts > 2].reshape(-1))] = True
    nonmanifold_vertices = int(np.count_nonzero(bad_vertex))

    # Components of the vertex graph (relabelled to the used vertices).
    e_local = np.searchsorted(used, edges)
    vg = coo_matrix((np.ones(n_edges, dtype=np.int8), (e_local[:, 0], e_local[:, 1])),
                    shape=(n_vertices, n_vertices))
    components, _ = connected_components(vg, directed=False)

    closed = boundary == 0 and nonmanifold == 0
    euler = n_vertices - n_edges + m
    genus = None
    if closed and oriented and nonmanifold_vertices == 0 and degenerate == 0:
        genus = (2 * components - euler) // 2
    return MeshTopology(
        n_vertices=n_vertices, n_edges=n_edges, n_faces=m, closed=closed,
        edge_manifold=nonmanifold == 0, vertex_manifold=nonmanifold_vertices == 0,
        oriented=oriented, components=int(components), euler=int(euler), genus=genus,
        boundary_edges=boundary, nonmanifold_edges=nonmanifold,
        nonmanifold_vertices=nonmanifold_vertices, degenerate_faces=degenerate,
    )
