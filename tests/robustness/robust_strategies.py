"""Hypothesis strategies for hostile clouds and parameters, and the check every wrap must pass.

A cloud is drawn as a few choices (shape, size, seed, duplicates, outliers, scale, offset, dtype)
and built with NumPy from the seed: cheap to draw at 50,000 points, and the choices shrink well.
"""

from __future__ import annotations

import os
import re

import numpy as np
from hypothesis import strategies as st

from foil_addon.core import FoilParams
from foil_addon.core.geometry import quality

PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
#: per profile: the largest cloud, and a foil budget that keeps one ci wrap near a second
LIMITS = {
    "ci": dict(max_points=600, max_resolution=160, max_subdivisions=1, max_iterations=60),
    "long": dict(max_points=50_000, max_resolution=1000, max_subdivisions=2, max_iterations=400),
}[PROFILE]
ENCLOSURE_TOL = 1e-3   # of the cloud's bounding-box diagonal
#: what a refusal must talk about: the points, or the FoilParams field to change
CLEAR_REFUSAL = re.compile(r"points|FoilParams\.\w+|memory")

SHAPES = ("blob", "cube", "sphere", "coplanar", "collinear", "clusters", "few_distinct")


def build_cloud(shape: str, n: int, seed: int, duplicates: float, outliers: int,
                log_scale: float, offset: float, dtype: str) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if shape == "blob":
        P = rng.normal(size=(n, 3))
    elif shape == "cube":
        P = rng.uniform(-1, 1, size=(n, 3))
    elif shape == "sphere":
        P = rng.normal(size=(n, 3))
        P /= np.linalg.norm(P, axis=1, keepdims=True)
    elif shape == "coplanar":  # a tilted plane
        uv = rng.uniform(-1, 1, size=(n, 2))
        basis = np.linalg.qr(rng.normal(size=(3, 3)))[0][:, :2]
        P = uv @ basis.T
    elif shape == "collinear":
        P = rng.uniform(-1, 1, size=(n, 1)) * rng.normal(size=3)
    elif shape == "clusters":  # a few tight clumps far apart
        centres = rng.uniform(-1, 1, size=(rng.integers(2, 6), 3))
        P = centres[rng.integers(0, len(centres), n)] + 1e-3 * rng.normal(size=(n, 3))
    else:  # few_distinct: 1 to 6 distinct points, repeated
        distinct = rng.normal(size=(rng.integers(1, 7), 3))
        P = distinct[rng.integers(0, len(distinct), n)]
    if duplicates > 0:
        P = np.concatenate([P, P[rng.integers(0, n, int(duplicates * n))]])
    if outliers:
        size = float(np.linalg.norm(np.ptp(P, axis=0))) or 1.0
        directions = rng.normal(size=(outliers, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        P = np.concatenate([P, 1000 * size * directions])
    P = P * 10.0 ** log_scale + offset * 10.0 ** log_scale
    return rng.permutation(P).astype(dtype)


@st.composite
def clouds(draw, max_points: int | None = None):
    """(points, description): the description is what a failure report needs to rebuild it."""
    spec = dict(
        shape=draw(st.sampled_from(SHAPES)),
        n=draw(st.integers(4, max_points or LIMITS["max_points"])),
        seed=draw(st.integers(0, 2**32 - 1)),
        duplicates=draw(st.sampled_from([0.0, 0.0, 0.5, 2.0])),
        outliers=draw(st.sampled_from([0, 0, 1, 3])),
        log_scale=draw(st.floats(-6, 6)),
        offset=draw(st.sampled_from([0.0, 0.0, 5.0, 1e3])),
        dtype=draw(st.sampled_from(["float64", "float32"])),
    )
    return build_cloud(**spec), spec


def _optional(strategy):
    return st.one_of(st.none(), strategy)


@st.composite
def params(draw, diagonal: float):
    """FoilParams within the documented ranges (soft ranges of the UI where a field has no hard
    maximum); lengths drawn as fractions of ``diagonal``, the foil kept small for speed."""
    length = st.floats(1e-4, 0.2).map(lambda f: f * diagonal)
    return FoilParams(
        resolution=draw(_optional(st.integers(12, LIMITS["max_resolution"]))),
        subdivisions=draw(st.integers(0, LIMITS["max_subdivisions"])),
        margin=draw(st.floats(0.01, 10)),
        pressure=draw(st.floats(1e-3, 10)),
        stiffness=draw(st.floats(1e-3, 10)),
        mass=draw(st.floats(1e-3, 10)),
        rest_length_ratio=draw(st.floats(0.05, 1.5)),
        damping=draw(_optional(st.floats(1e-3, 20))),
        time_step=draw(_optional(st.floats(1e-4, 1))),
        integrator=draw(st.sampled_from(["euler", "semi-implicit"])),
        snapping_tolerance=draw(_optional(length)),
        distance_factor_strength=draw(st.floats(0, 10)),
        contact_thickness=draw(_optional(length)),
        support_radius=draw(_optional(length)),
        self_collision=draw(st.booleans()),
        smoothing=draw(st.floats(0, 0.99)),
        smoothing_interval=draw(st.integers(1, 10)),
        smoothing_passes=draw(st.integers(1, 8)),
        split_length=draw(st.one_of(st.just(0.0), st.floats(1.2, 4.0))),
        collapse_length=draw(st.one_of(st.just(0.0), st.floats(0.3, 0.95))),
        edge_flips=draw(st.booleans()),
        min_angle=draw(st.floats(0, 59)),
        epsilon=draw(_optional(length)),
        max_iterations=draw(st.integers(1, LIMITS["max_iterations"])),
        record_every=draw(st.integers(1, 10)),
        max_frames=draw(st.integers(2, 50)),
    )


def small_params(max_iterations: int | None = None) -> FoilParams:
    """Default physics on a small foil: what the cloud tests vary is the cloud."""
    return FoilParams(resolution=42, subdivisions=1,
                      max_iterations=max_iterations or LIMITS["max_iterations"])


def assert_valid_foil(result, points) -> None:
    """Closed, oriented, manifold, one piece, no self-intersection, finite, history consistent."""
    V, F = result.vertices, result.faces
    assert np.isfinite(V).all(), "non-finite foil vertices"
    assert F.ndim == 2 and F.shape[1] == 3 and F.min() >= 0 and F.max() < len(V)
    topo = quality.edge_topology(F)
    assert topo.valid_closed_manifold and topo.components == 1, topo
    assert not quality.degenerate_faces(V, F).any(), "degenerate (zero-area) faces"
    assert not quality.has_self_intersection(V, F), "the foil intersects itself"
    assert np.isfinite(result.frames).all() and result.frames.shape[1:] == V.shape
    assert np.allclose(result.frames[-1], V, rtol=1e-5,
                       atol=1e-5 * max(quality.bbox_diagonal(points), 1e-300))
    assert result.message  # that it says why the run stopped: test_core_findings.py


def unenclosed(result, points) -> np.ndarray:
    """Indices of the points neither inside the foil nor within the tolerance of its surface."""
    P = np.asarray(points, dtype=np.float64)
    tol = ENCLOSURE_TOL * quality.bbox_diagonal(P)
    return np.flatnonzero(~quality.enclosure(result.vertices, result.faces, P, tol))


def assert_clear_refusal(exc: ValueError) -> None:
    text = str(exc)
    assert len(text) > 20 and CLEAR_REFUSAL.search(text), f"unclear error: {text!r}"
