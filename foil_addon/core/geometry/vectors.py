"""Cross products and lengths of 3-vectors, written out component by component.

``np.cross`` and ``np.linalg.norm(v, axis=-1)`` move axes and reduce over a strided axis of
three; on the (m, 3) arrays of a foil they take five to seven times as long as the arithmetic.
These compute the same products, sums and differences in the same order, so the results are the
same to the last bit (the simulation's trajectories do not change).
"""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (length 3), broadcasting like ``np.cross``."""
    a, b = np.asarray(a), np.asarray(b)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    np.multiply(a1, b2, out=out[..., 0])
    out[..., 0] -= a2 * b1
    np.multiply(a2, b0, out=out[..., 1])
    out[..., 1] -= a0 * b2
    np.multiply(a0, b1, out=out[..., 2])
    out[..., 2] -= a1 * b0
    return out


def norms(v: np.ndarray) -> np.ndarray:
    """Euclidean length over the last axis (length 3)."""
    v = np.asarray(v)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)


def dot(u, v):
    """Row-wise dot products over the last axis, any leading shape."""
    return np.einsum("...k,...k->...", u, v)


def dot3(u, v):
    """Dot products over the first axis of (3, ...) arrays or of three columns, without
    temporaries of that shape."""
    out = u[0] * v[0]
    out += u[1] * v[1]
    out += u[2] * v[2]
    return out
