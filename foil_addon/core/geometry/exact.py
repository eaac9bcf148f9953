"""Orientation predicates with the sign always right: a float filter, exact integers when unsure.

``orient(a, b, c, d)`` is det[b - a, c - a, d - a]. In float64 its sign is trustworthy only when
the value is larger than the rounding error of computing it; below that bound (nearly coplanar
points, as midpoint subdivision makes: the children of one face lie in its plane up to round-off)
the sign is noise, and a self-intersection test built on it reports touches as crossings. Those
few values are recomputed exactly: every float64 is an integer times a power of two, so the
coordinates become Python integers on one common scale and the determinant is exact.
``orient2`` is the same for one component of a cross product: the orientation of three points
seen along a coordinate axis, which is what decides where coplanar triangles overlap.
"""

from __future__ import annotations

import numpy as np

# Shewchuk's bound for the float evaluation of orient3d is (7 + 56 eps) eps times the permanent;
# a little more is taken for our order of operations (differences from a, then the triple product).
_ERROR_FACTOR = 16.0 * np.finfo(np.float64).eps
# Shewchuk's orient2d bound is (3 + 16 eps) eps times |left| + |right| (differences included).
_ERROR_FACTOR_2D = 8.0 * np.finfo(np.float64).eps
# Products that underflow are off by less than the smallest normal number, whatever their size.
_UNDERFLOW = np.finfo(np.float64).tiny


def _triple(u, v, w):
    """u . (v x w) over the last axis, written out so that it also runs on integer object arrays."""
    return (u[..., 0] * (v[..., 1] * w[..., 2] - v[..., 2] * w[..., 1])
            - u[..., 1] * (v[..., 0] * w[..., 2] - v[..., 2] * w[..., 0])
            + u[..., 2] * (v[..., 0] * w[..., 1] - v[..., 1] * w[..., 0]))


def _permanent(u, v, w):
    """The same expansion in absolute values: what the rounding error is proportional to."""
    u, v, w = np.abs(u), np.abs(v), np.abs(w)
    return (u[..., 0] * (v[..., 1] * w[..., 2] + v[..., 2] * w[..., 1])
            + u[..., 1] * (v[..., 0] * w[..., 2] + v[..., 2] * w[..., 0])
            + u[..., 2] * (v[..., 0] * w[..., 1] + v[..., 1] * w[..., 0]))


def _as_integers(values: np.ndarray) -> np.ndarray:
    """Float64 values as exact Python integers, all multiplied by the same power of two."""
    mantissa, exponent = np.frexp(values)
    digits = (mantissa * 2.0 ** 53).astype(np.int64)         # exact: 53 significant bits
    exponent = exponent.astype(np.int64) - 53
    low = int(exponent[digits != 0].min()) if np.any(digits != 0) else 0
    shift = np.maximum(exponent - low, 0).astype(object)
    return digits.astype(object) * (2 ** shift)


def _exact_signs(a, b, c, d) -> np.ndarray:
    """Exact signs of orient for rows of (k, 3) float64 points."""
    whole = _as_integers(np.stack([a, b, c, d]))
    a, b, c, d = whole
    value = _triple(b - a, c - a, d - a)
    return np.array([(v > 0) - (v < 0) for v in value.ravel()], dtype=np.float64)


def orient(a, b, c, d) -> np.ndarray:
    """det[b - a, c - a, d - a] (six times the signed volume of abcd), batched, broadcasting.

    The magnitude is the float64 value; its sign is exact (a value whose sign the float could not
    settle is replaced by -1, 0 or +1 from exact arithmetic).
    """
    a, b, c, d = np.broadcast_arrays(*(np.asarray(t, dtype=np.float64) for t in (a, b, c, d)))
    u, v, w = b - a, c - a, d - a
    value = _triple(u, v, w)
    unsure = np.abs(value) <= _ERROR_FACTOR * _permanent(u, v, w) + _UNDERFLOW
    if unsure.any():
        value = np.array(value, dtype=np.float64)
        value[unsure] = _exact_signs(a[unsure], b[unsure], c[unsure], d[unsure])
    return value


def _exact_cross_signs(a, b, c, i, j) -> np.ndarray:
    """Exact signs of (b - a)_i (c - a)_j - (b - a)_j (c - a)_i for rows of (k, 3) points."""
    a, b, c = _as_integers(np.stack([a, b, c]))
    rows = np.arange(len(a))
    u, v = b - a, c - a
    value = u[rows, i] * v[rows, j] - u[rows, j] * v[rows, i]
    return np.array([(x > 0) - (x < 0) for x in value], dtype=np.float64)


def orient2(a, b, c, axis) -> np.ndarray:
    """((b - a) x (c - a))[axis]: the orientation of a, b, c seen along coordinate ``axis``
    (an int or an array broadcasting with the points' rows), batched over (N, 3) points.

    Like ``orient``, the float value with an exact sign. For points in one plane whose normal
    has a non-zero ``axis`` component, its sign is the points' orientation within that plane
    (test_quality.py::test_exact_2d_orientation_of_nearly_collinear_points)."""
    a, b, c = np.broadcast_arrays(*(np.asarray(t, dtype=np.float64) for t in (a, b, c)))
    axis = np.broadcast_to(np.asarray(axis, dtype=np.int64), a.shape[:-1])
    i, j = (axis + 1) % 3, (axis + 2) % 3
    u, v = b - a, c - a

    def part(t, k):
        return np.take_along_axis(t, k[..., None], axis=-1)[..., 0]

    left, right = part(u, i) * part(v, j), part(u, j) * part(v, i)
    value = left - right
    unsure = np.abs(value) <= _ERROR_FACTOR_2D * (np.abs(left) + np.abs(right)) + _UNDERFLOW
    if unsure.any():
        value = np.array(value, dtype=np.float64)
        value[unsure] = _exact_cross_signs(a[unsure], b[unsure], c[unsure], i[unsure], j[unsure])
    return value
