"""The surface-reconstruction methods the benchmark compares, one function each.

Every method takes the cloud (``points``, (n, 3) float64) and a context ``ctx`` with the cloud's
``spacing`` (mean nearest-neighbour distance) and ``diag`` (bounding-box diagonal), and returns a
``MethodOutput``: the mesh, the seconds spent in the library call itself (``core_s``), the seconds spent
converting to and from the library's own data structures (``convert_s``), and free-form ``extra``
figures (the foil's iterations, the parameters used).

This module is imported only inside a worker process (``bench/worker.py``): each method runs in its own
process, so its peak memory is its own and a crash or a missing package takes down only that row.
Imports of the peer libraries happen inside the functions for the same reason. The worker's environment
holds OpenMP/BLAS to ``ctx["threads"]`` threads (default 1, see run.py ``--threads``); PyMeshLab's
Poisson takes its thread count as a parameter and gets the same number, and so do the foil's k-d tree
queries (``foil_addon.core.geometry.parallel``).

The parameter choices below are the benchmark's, stated in BENCHMARKS.md:

* CGAL 3D alpha wrapping: alpha = 2 and 4 times the mean spacing, offset = alpha / 30.
* Open3D: normals from 30 nearest neighbours, oriented consistently over the 10-NN tangent-plane graph,
  global sign chosen so the normals point outward (see ``_outward_sign``); screened Poisson at depth 8,
  untrimmed; ball pivoting with radii 1, 2, 4 times the spacing; alpha shape with alpha = 0.1 diag.
* PyMeshLab: its own point-cloud normals (10 NN, globally signed outward as for Open3D); screened
  Poisson at depth 8; ball pivoting with ball radius 2 times the spacing.
* SciPy ConvexHull (Qhull), triangles oriented outward.
* The foil: ``foil_addon.core.wrap`` with default ``FoilParams`` (``target_vertices`` for the scaling run).
* Blender's own tools (Geometry Nodes Points to Volume -> Volume to Mesh, the Shrinkwrap modifier on an
  icosphere, the Blender 5 SDF grid nodes): bench/blender_methods.py, which says which settings an
  artist would choose and why. They run in the project's Python, which has ``bpy`` (``runtime``).
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np


class Unavailable(RuntimeError):
    """The method does not exist in the installed version (a row 'not run', not a failure)."""


@dataclass
class MethodOutput:
    vertices: np.ndarray
    faces: np.ndarray
    core_s: float
    convert_s: float = 0.0
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Method:
    name: str
    """Key used on the command line, in cases.py and in the results files."""
    label: str
    """How the tables name it."""
    package: str
    """The distribution that provides it (for the version list and the 'failed: not installed' reason)."""
    func: object
    runtime: str = "peers"
    """Which Python runs it: 'peers' (.venv-bench, run.py --python) or 'project' (the one with bpy,
    run.py --project-python)."""


def _faces_array(faces) -> np.ndarray:
    f = np.asarray(faces, dtype=np.int64)
    return f.reshape(-1, 3)


def _outward_sign(points: np.ndarray, normals: np.ndarray) -> float:
    """+1 if a consistently oriented normal field points outward, -1 if inward.

    By the divergence theorem the integral of (x - c) . n over a closed surface is 3 times the enclosed
    volume, positive for outward normals whatever the shape (not only star-shaped ones); with area-uniform
    samples the mean of (p - c) . n estimates it up to a positive factor.
    """
    c = points.mean(axis=0)
    return 1.0 if float(np.mean(np.sum((points - c) * normals, axis=1))) >= 0.0 else -1.0


# -- the foil -------------------------------------------------------------------------------------------

def foil(points, ctx):
    from foil_addon.core import FoilParams, wrap
    from foil_addon.core.geometry import parallel

    parallel.QUERY_WORKERS = int(ctx.get("threads") or 1)   # the same thread count as the others
    kwargs = {}
    if ctx.get("target_vertices"):
        kwargs["target_vertices"] = int(ctx["target_vertices"])
    params = FoilParams(**kwargs)
    t0 = time.perf_counter()
    result = wrap(points, params)
    core = time.perf_counter() - t0
    iterations = int(result.iterations)
    extra = {
        "iterations": iterations,
        "s_per_iteration": core / iterations if iterations else None,
        "converged": bool(result.converged),
        "message": str(result.message),
        "final_vertices": int(len(result.vertices)),
        "fixed_vertices": int(np.count_nonzero(result.fixed)) if result.fixed is not None else None,
    }
    stats = result.stats or {}
    if "level" in stats and len(stats["level"]):
        extra["levels"] = int(np.max(stats["level"])) + 1
    return MethodOutput(np.asarray(result.vertices, float), _faces_array(result.faces), core, 0.0, extra)


# -- SciPy convex hull ----------------------------------------------------------------------------------

def convex_hull(points, ctx):
    from scipy.spatial import ConvexHull

    t0 = time.perf_counter()
    hull = ConvexHull(points)
    core = time.perf_counter() - t0
    t1 = time.perf_counter()
    tri = hull.simplices.astype(np.int64)
    # Qhull's simplices are not consistently oriented: flip those whose normal disagrees with the facet
    # plane's outward normal, then keep only the hull's vertices.
    a, b, c = (points[tri[:, i]] for i in range(3))
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0
    tri[flip] = tri[flip][:, ::-1]
    used = np.unique(tri)
    remap = np.full(len(points), -1, np.int64)
    remap[used] = np.arange(len(used))
    conv = time.perf_counter() - t1
    return MethodOutput(points[used].copy(), remap[tri], core, conv, {})


# -- CGAL 3D alpha wrapping -----------------------------------------------------------------------------

def _read_off(path: str):
    with open(path, "rb") as fh:
        header = fh.readline().strip()
        if header != b"OFF":
            raise RuntimeError(f"unexpected OFF header {header!r}")
        line = fh.readline()
        while line.strip().startswith(b"#") or not line.strip():
            line = fh.readline()
        nv, nf, _ = (int(x) for x in line.split())
        data = fh.read()
    tokens = np.array(data.split(), dtype=np.float64) if nv or nf else np.zeros(0)
    verts = tokens[: 3 * nv].reshape(nv, 3)
    rest = tokens[3 * nv:].astype(np.int64)
    if nf and not np.all(rest.reshape(nf, -1)[:, 0] == 3):
        raise RuntimeError("CGAL output has non-triangular faces")
    faces = rest.reshape(nf, 4)[:, 1:] if nf else np.zeros((0, 3), np.int64)
    return verts, faces


def _cgal(points, ctx, factor):
    from CGAL.CGAL_Alpha_wrap_3 import Point_3_Vector, alpha_wrap_3
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    alpha = factor * ctx["spacing"]
    offset = alpha / 30.0
    t0 = time.perf_counter()
    vec = Point_3_Vector()
    for x, y, z in points.tolist():
        vec.append(Point_3(x, y, z))
    out = Polyhedron_3()
    conv = time.perf_counter() - t0
    t1 = time.perf_counter()
    # Signature of the installed SWIG binding (cgal 6.0.1 on PyPI):
    #   alpha_wrap_3(Point_3_Vector points, double alpha, double offset, Polyhedron_3 out)
    alpha_wrap_3(vec, float(alpha), float(offset), out)
    core = time.perf_counter() - t1
    t2 = time.perf_counter()
    tmpdir = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
    fd, path = tempfile.mkstemp(suffix=".off", dir=tmpdir)
    os.close(fd)
    try:
        out.write_to_file(path, 17)
        verts, faces = _read_off(path)
    finally:
        os.unlink(path)
    conv += time.perf_counter() - t2
    return MethodOutput(verts, faces, core, conv, {"alpha": alpha, "offset": offset})


def cgal_alpha_wrap_2x(points, ctx):
    return _cgal(points, ctx, 2.0)


def cgal_alpha_wrap_4x(points, ctx):
    return _cgal(points, ctx, 4.0)


# -- Open3D ---------------------------------------------------------------------------------------------

def _o3d_cloud(points, with_normals: bool):
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if with_normals:
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=30))
        pcd.orient_normals_consistent_tangent_plane(10)
        normals = np.asarray(pcd.normals)
        if _outward_sign(points, normals) < 0:
            pcd.normals = o3d.utility.Vector3dVector(-normals)
    return pcd


def _o3d_mesh(mesh):
    return np.asarray(mesh.vertices, dtype=np.float64).copy(), _faces_array(np.asarray(mesh.triangles))


def open3d_poisson(points, ctx):
    import open3d as o3d

    t0 = time.perf_counter()
    pcd = _o3d_cloud(points, with_normals=True)
    mesh, _densities = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=8)
    core = time.perf_counter() - t0
    t1 = time.perf_counter()
    v, f = _o3d_mesh(mesh)
    return MethodOutput(v, f, core, time.perf_counter() - t1, {"depth": 8, "trimmed": False})


def open3d_ball_pivoting(points, ctx):
    import open3d as o3d

    radii = [ctx["spacing"] * k for k in (1.0, 2.0, 4.0)]
    t0 = time.perf_counter()
    pcd = _o3d_cloud(points, with_normals=True)
    mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(
        pcd, o3d.utility.DoubleVector(radii))
    core = time.perf_counter() - t0
    t1 = time.perf_counter()
    v, f = _o3d_mesh(mesh)
    return MethodOutput(v, f, core, time.perf_counter() - t1, {"radii": radii})


def open3d_alpha_shape(points, ctx):
    import open3d as o3d

    alpha = 0.1 * ctx["diag"]
    t0 = time.perf_counter()
    pcd = _o3d_cloud(points, with_normals=False)
    mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_alpha_shape(pcd, alpha)
    core = time.perf_counter() - t0
    t1 = time.perf_counter()
    v, f = _o3d_mesh(mesh)
    return MethodOutput(v, f, core, time.perf_counter() - t1, {"alpha": alpha})


# -- PyMeshLab ------------------------------------------------------------------------------------------

def _pml_set(points):
    import pymeshlab as ml

    ms = ml.MeshSet()
    ms.add_mesh(ml.Mesh(vertex_matrix=np.ascontiguousarray(points, dtype=np.float64)))
    return ms


def _pml_normals(ms, points):
    import pymeshlab as ml

    ms.compute_normal_for_point_clouds(k=10, smoothiter=0)
    normals = ms.current_mesh().vertex_normal_matrix()
    if _outward_sign(points, normals) < 0:
        ms.clear()
        ms.add_mesh(ml.Mesh(vertex_matrix=np.ascontiguousarray(points, dtype=np.float64),
                            v_normals_matrix=np.ascontiguousarray(-normals, dtype=np.float64)))


def _pml_mesh(ms):
    m = ms.current_mesh()
    return np.asarray(m.vertex_matrix(), np.float64).copy(), _faces_array(m.face_matrix())


def pymeshlab_poisson(points, ctx):
    t0 = time.perf_counter()
    ms = _pml_set(points)
    conv = time.perf_counter() - t0
    t1 = time.perf_counter()
    _pml_normals(ms, points)
    ms.generate_surface_reconstruction_screened_poisson(depth=8, threads=int(ctx.get("threads") or 1))
    core = time.perf_counter() - t1
    t2 = time.perf_counter()
    v, f = _pml_mesh(ms)
    return MethodOutput(v, f, core, conv + time.perf_counter() - t2, {"depth": 8})


def pymeshlab_ball_pivoting(points, ctx):
    import pymeshlab as ml

    radius = 2.0 * ctx["spacing"]
    t0 = time.perf_counter()
    ms = _pml_set(points)
    conv = time.perf_counter() - t0
    t1 = time.perf_counter()
    _pml_normals(ms, points)
    ms.generate_surface_reconstruction_ball_pivoting(ballradius=ml.PureValue(radius))
    core = time.perf_counter() - t1
    t2 = time.perf_counter()
    v, f = _pml_mesh(ms)
    return MethodOutput(v, f, core, conv + time.perf_counter() - t2, {"ball_radius": radius})


# -- Blender (bench/blender_methods.py, imported only where bpy is) -------------------------------------

def blender_points_to_volume(points, ctx):
    from blender_methods import points_to_volume

    return points_to_volume(points, ctx)


def blender_shrinkwrap(points, ctx):
    from blender_methods import shrinkwrap

    return shrinkwrap(points, ctx)


def blender_sdf_grid(points, ctx):
    from blender_methods import sdf_grid

    return sdf_grid(points, ctx)


METHODS = {m.name: m for m in (
    Method("foil", "Foil (this project)", "foil_addon", foil),
    Method("cgal_wrap_2x", "CGAL alpha wrap, alpha=2d", "cgal", cgal_alpha_wrap_2x),
    Method("cgal_wrap_4x", "CGAL alpha wrap, alpha=4d", "cgal", cgal_alpha_wrap_4x),
    Method("o3d_poisson", "Open3D screened Poisson (depth 8)", "open3d", open3d_poisson),
    Method("o3d_bpa", "Open3D ball pivoting", "open3d", open3d_ball_pivoting),
    Method("o3d_alpha", "Open3D alpha shape", "open3d", open3d_alpha_shape),
    Method("pml_poisson", "PyMeshLab screened Poisson (depth 8)", "pymeshlab", pymeshlab_poisson),
    Method("pml_bpa", "PyMeshLab ball pivoting", "pymeshlab", pymeshlab_ball_pivoting),
    Method("hull", "SciPy ConvexHull (floor)", "scipy", convex_hull),
    Method("gn_volume", "Blender GN Points to Volume -> Volume to Mesh", "bpy", blender_points_to_volume,
           "project"),
    Method("shrinkwrap", "Blender Shrinkwrap (Nearest Vertex) on an icosphere", "bpy", blender_shrinkwrap,
           "project"),
    Method("gn_sdf", "Blender 5 GN Points to SDF Grid -> Grid to Mesh", "bpy", blender_sdf_grid,
           "project"),
)}
