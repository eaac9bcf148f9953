"""The figures measured on every method's mesh, computed with foil_addon.core's quality functions.

This module only calls the project's own measuring code (``foil_addon.core.geometry.quality``: edge_topology,
self_intersections, enclosure, point_mesh_distance, chamfer_hausdorff, triangle_min_angles) and
turns the answers into the benchmark's figures; it re-implements none of them. A function the core
does not (yet) have is reported as ``"n/a: ..."`` in the figure, not computed here.

Bench-specific choices (stated in BENCHMARKS.md):

* "on the surface" means within ``SURFACE_TOL`` = 1e-3 of the cloud's bounding-box diagonal;
* a point is "enclosed" when its generalised winding number is >= 0.5 or it is on the surface
  (``quality.enclosure``);
* above ``MAX_ENCLOSURE_QUERIES`` points, the enclosed share is estimated on a fixed random subset of
  that many points (the count used is recorded as ``enclosed_queries``);
* every distance is divided by the bounding-box diagonal of the cloud.
"""

from __future__ import annotations

import importlib
import time

import numpy as np

SURFACE_TOL = 1e-3
MAX_ENCLOSURE_QUERIES = 10_000
SEED = 20240601

_MODULES = (
    "foil_addon.core.geometry.quality",
    "foil_addon.core.geometry.topology",
    "foil_addon.core.geometry.intersect",
    "foil_addon.core.geometry.winding",
    "foil_addon.core.geometry.distance",
    "foil_addon.core.geometry.mesh",
    "foil_testkit.clouds",
)


class Missing(LookupError):
    pass


def core_function(name: str):
    """The first of foil_addon.core's quality modules that defines ``name``."""
    for mod in _MODULES:
        try:
            module = importlib.import_module(mod)
        except ImportError:
            continue
        if hasattr(module, name):
            return getattr(module, name)
    raise Missing(f"n/a: foil_addon.core has no {name}()")


def _unit(x, diag):
    return None if x is None else float(x) / diag


def measure(V, F, points, truth, diag, progress=None) -> dict:
    """All figures of one mesh; ``truth`` is (true_vertices, true_faces) or None.

    ``progress(partial_dict)`` is called after each group so a caller can save what is done.
    """
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    out: dict = {"faces": int(len(F))}
    timing: dict = {}
    out["metric_seconds"] = timing

    def group(name, fn):
        t0 = time.perf_counter()
        try:
            out.update(fn())
        except Missing as exc:
            out[name + "_error"] = str(exc)
        except Exception as exc:  # noqa: BLE001 - one failed figure must not hide the others
            out[name + "_error"] = f"error: {type(exc).__name__}: {exc}"[:300]
        timing[name] = time.perf_counter() - t0
        if progress is not None:
            progress(dict(out))

    empty = len(F) == 0

    def topology():
        t = core_function("edge_topology")(F)
        return {"closed": bool(t.closed), "edge_manifold": bool(t.edge_manifold),
                "vertex_manifold": bool(t.vertex_manifold), "oriented": bool(t.oriented),
                "components": int(t.components), "genus": t.genus,
                "boundary_edges": int(t.boundary_edges), "nonmanifold_edges": int(t.nonmanifold_edges),
                "nonmanifold_vertices": int(t.nonmanifold_vertices),
                "degenerate_faces": int(t.degenerate_faces)}

    def parts():
        return closed_parts(F)

    def angles():
        if empty:
            return {"min_angle_min": None, "min_angle_p5": None, "min_angle_mean": None}
        a = np.asarray(core_function("triangle_min_angles")(V, F), dtype=np.float64)
        a = a[np.isfinite(a)]
        if not len(a):
            return {"min_angle_min": None, "min_angle_p5": None, "min_angle_mean": None}
        return {"min_angle_min": float(a.min()), "min_angle_p5": float(np.percentile(a, 5)),
                "min_angle_mean": float(a.mean())}

    def distances():
        if empty:
            return {"on_surface": 0.0, "point_dist_max": None, "point_dist_mean": None}
        d = np.asarray(core_function("point_mesh_distance")(V, F, points), dtype=np.float64)
        d = np.abs(d.reshape(-1))
        return {"on_surface": float(np.mean(d <= SURFACE_TOL * diag)),
                "point_dist_max": _unit(d.max(), diag), "point_dist_mean": _unit(d.mean(), diag)}

    def enclosure():
        if empty:
            return {"enclosed": 0.0, "enclosed_queries": int(len(points))}
        idx = np.arange(len(points))
        if len(points) > MAX_ENCLOSURE_QUERIES:
            idx = np.sort(np.random.default_rng(SEED).choice(len(points), MAX_ENCLOSURE_QUERIES,
                                                             replace=False))
        inside = np.asarray(core_function("enclosure")(V, F, points[idx], SURFACE_TOL * diag), bool)
        return {"enclosed": float(np.mean(inside)), "enclosed_queries": int(len(idx))}

    def intersections():
        if empty:
            return {"self_intersections": 0}
        pairs = core_function("self_intersections")(V, F)
        return {"self_intersections": int(len(pairs))}

    def to_truth():
        if truth is None:
            return {"chamfer": None, "hausdorff": None, "truth": "none"}
        if empty:
            return {"chamfer": None, "hausdorff": None}
        tv, tf = truth
        res = core_function("chamfer_hausdorff")(V, F, tv, tf)
        chamfer, hausdorff = _chamfer_hausdorff_values(res)
        return {"chamfer": _unit(chamfer, diag), "hausdorff": _unit(hausdorff, diag)}

    group("topology", topology)
    group("parts", parts)
    group("angles", angles)
    group("distance", distances)
    group("enclosure", enclosure)
    group("truth", to_truth)
    group("intersections", intersections)  # last: the costliest on large meshes
    return out


def closed_parts(F) -> dict:
    """The components that are closed 2-manifolds, and their handles: Euler characteristic
    V - E + F = 2 - 2g per closed component (tests/bench/test_metrics_parts.py).

    ``edge_topology`` gives a genus only when the whole mesh is closed; a volume mesh with one open
    sliver still has its closed shells counted here."""
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if not len(F):
        return {"closed_components": 0, "closed_genus": 0}
    edges, edge_of, counts = core_function("unique_edges")(F)
    label = vertex_pieces(F, edges)
    face_comp = label[F[:, 0]]
    n_comp = int(label.max()) + 1
    faces = np.bincount(face_comp, minlength=n_comp)
    edge_comp = label[edges[:, 0]]
    n_edges = np.bincount(edge_comp, minlength=n_comp)
    bad = np.bincount(edge_comp[counts != 2], minlength=n_comp)
    used = np.unique(F)
    verts = np.bincount(label[used], minlength=n_comp)
    closed = (faces > 0) & (bad == 0)
    euler = verts - n_edges + faces
    genus = (2 - euler[closed]) // 2
    return {"closed_components": int(np.count_nonzero(closed)), "closed_genus": int(genus.sum())}


def vertex_pieces(F, edges=None) -> np.ndarray:
    """The connected piece of every vertex index of ``F`` (0 .. pieces - 1; an unused index is a
    piece of its own): what closed_parts counts and bench/side_by_side.py colours."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if edges is None:
        edges = core_function("unique_edges")(F)[0]
    n = int(F.max()) + 1 if len(F) else 0
    graph = coo_matrix((np.ones(len(edges), np.int8), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _chamfer_hausdorff_values(res):
    """Accept a (chamfer, hausdorff) pair, a dict, or an object with those attributes."""
    if isinstance(res, dict):
        return res["chamfer"], res["hausdorff"]
    if hasattr(res, "chamfer"):
        return res.chamfer, res.hausdorff
    chamfer, hausdorff = res[0], res[1]
    return chamfer, hausdorff
