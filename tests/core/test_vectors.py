"""The written-out cross products and lengths give numpy's results to the last bit."""

import numpy as np
import pytest

from foil_addon.core.geometry.vectors import cross, norms


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_cross_and_norms_are_numpy_s_to_the_bit(dtype):
    rng = np.random.default_rng(3)
    a = (rng.standard_normal((5000, 3)) * 10.0 ** rng.integers(-8, 8, (5000, 1))).astype(dtype)
    b = (rng.standard_normal((5000, 3)) * 10.0 ** rng.integers(-8, 8, (5000, 1))).astype(dtype)
    got = cross(a, b)
    assert got.dtype == dtype
    assert np.array_equal(got, np.cross(a, b))
    assert np.array_equal(norms(a), np.linalg.norm(a, axis=1))


def test_they_broadcast_over_leading_axes_like_numpy():
    rng = np.random.default_rng(4)
    n, e = rng.random((40, 1, 3)), rng.random((40, 3, 3))
    assert np.array_equal(cross(n, e), np.cross(n, e))
    assert np.array_equal(norms(e), np.linalg.norm(e, axis=2))
    assert cross(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])).tolist() == [0, 0, 1]
