"""Deterministic test clouds with their true surfaces, for tests, benchmarks and the demo.

Each cloud is sampled area-uniformly on a known surface and carries that surface as a triangle
mesh, so a wrap can be scored by its Chamfer distance to the truth. Nothing here needs
../shared; ``load_model`` reads it when present and says so clearly when not.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from foil_addon.core.geometry.distance import sample_surface
from foil_addon.core.fileio.pointio import read_mesh
from foil_addon.core.geometry.quality import bbox_diagonal
from .testshapes import dented_box, icosphere, l_polygon, prism_mesh, star_polygon, torus_mesh


@dataclass(frozen=True)
class SampledCloud:
    """Points sampled from a known surface: what the tests and the benchmark wrap and score."""

    points: np.ndarray
    """(n, 3) float64 samples."""
    true_vertices: np.ndarray
    true_faces: np.ndarray
    """The surface the points were drawn from (closed and outward unless noted)."""
    name: str

    def __array__(self, dtype=None, copy=None):
        """So that ``np.asarray(cloud)`` (and ``wrap(cloud, ...)``) sees the points."""
        return self.points if dtype is None else self.points.astype(dtype)

    def __len__(self) -> int:
        return len(self.points)


def paper_box(half_width: float = 1.0) -> SampledCloud:
    """The paper's 12-point box: 8 corners and the 4 side-face centres moved in to 85%.

    The true surface is the box with each side face dented into a pyramid towards its point.
    """
    V, F = dented_box(half_width, dent=0.85)
    return SampledCloud(V.copy(), V, F, "paper_box")


def paper_four_points(half_width: float = 1.0) -> SampledCloud:
    """The 4 coplanar dent points of ``paper_box`` alone; their true surface is a flat rhombus
    (two triangles, open), which a closed wrap can only approach as a doubled sheet."""
    P = dented_box(half_width, dent=0.85)[0][8:]  # +x, -x, +y, -y
    F = np.array([[0, 2, 1], [0, 1, 3]], dtype=np.int64)
    return SampledCloud(P.copy(), P, F, "paper_four_points")


def _sampled(V, F, n, seed, name) -> SampledCloud:
    return SampledCloud(sample_surface(V, F, n, np.random.default_rng(seed)), V, F, name)


def sphere(n: int = 2000, seed: int = 0, radius: float = 1.0) -> SampledCloud:
    """Uniform on the exact sphere (normalised Gaussians); truth: a 20480-face icosphere."""
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, 3))
    P *= radius / np.linalg.norm(P, axis=1, keepdims=True)
    V, F = icosphere(5, radius)
    return SampledCloud(P, V, F, "sphere")


def l_prism(n: int = 2000, seed: int = 0) -> SampledCloud:
    """L-shaped prism (non-convex, 2 x 2 x 1 minus a quarter), sampled on its exact faces."""
    V, F = prism_mesh(l_polygon(), height=1.0, centre=(-0.25, -0.25))
    return _sampled(V, F, n, seed, "l_prism")


def star_prism(n: int = 2000, seed: int = 0, inner: float = 0.5) -> SampledCloud:
    """Five-pointed star (outer radius 1, inner ``inner``) extruded to height 0.5."""
    V, F = prism_mesh(star_polygon(5, 1.0, inner), height=0.5, centre=(0.0, 0.0))
    return _sampled(V, F, n, seed, "star_prism")


def torus(n: int = 3000, seed: int = 0, major: float = 1.0, minor: float = 0.35) -> SampledCloud:
    """Uniform on the exact torus (rejection on the area element); truth: a fine grid mesh."""
    rng = np.random.default_rng(seed)
    out = np.zeros((0, 2))
    while len(out) < n:  # batches, accepting each with probability (R + r cos v) / (R + r)
        u, v = rng.uniform(0, 2 * np.pi, (2, 2 * n))
        ok = rng.random(2 * n) * (major + minor) <= major + minor * np.cos(v)
        out = np.vstack([out, np.stack([u[ok], v[ok]], 1)])
    u, v = out[:n].T
    ring = major + minor * np.cos(v)
    P = np.stack([ring * np.cos(u), ring * np.sin(u), minor * np.sin(v)], axis=1)
    V, F = torus_mesh(major, minor, 192, 64)
    return SampledCloud(P, V, F, "torus")


def from_mesh(V, F, n: int, seed: int = 0, noise: float = 0.0, name: str = "mesh") -> SampledCloud:
    """Area-uniform samples of a mesh plus Gaussian noise of sigma = noise * bbox diagonal."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    rng = np.random.default_rng(seed)
    P = sample_surface(V, F, n, rng)
    if noise:
        P = P + rng.normal(scale=noise * bbox_diagonal(V), size=P.shape)
    return SampledCloud(P, V, F, name)


def merge_coincident(V, F):
    """Weld exactly coincident vertices; drop faces that collapse (a repeated index)."""
    V = np.asarray(V, dtype=np.float64)
    U, inverse = np.unique(V, axis=0, return_inverse=True)
    F = inverse.reshape(-1)[np.asarray(F, dtype=np.int64)]
    keep = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])
    return U, F[keep]


def models_dir() -> Path:
    """``$FOIL_MODELS_DIR``, else ../shared/models relative to the repository root."""
    env = os.environ.get("FOIL_MODELS_DIR")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "shared" / "models"


def model_path(name: str) -> Path:
    return models_dir() / f"{name}.obj"


def load_model(name: str, n: int = 5000, seed: int = 0, noise: float = 0.0) -> SampledCloud:
    """Sample ../shared/models/<name>.obj (welded); FileNotFoundError if it is not there."""
    path = model_path(name)
    if not path.is_file():
        raise FileNotFoundError(f"test model {name!r} not found at {path} "
                                "(../shared/models is absent on this machine)")
    V, F = merge_coincident(*read_mesh(path))
    return from_mesh(V, F, n, seed, noise, name)


def mean_spacing(points) -> float:
    """Mean nearest-neighbour distance between distinct points (duplicates do not count as 0)."""
    P = np.unique(np.asarray(points, dtype=np.float64).reshape(-1, 3), axis=0)
    if len(P) < 2:
        return 0.0
    d, _ = cKDTree(P).query(P, k=2)
    return float(d[:, 1].mean())
