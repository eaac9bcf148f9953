"""The strings between neighbouring points: the k nearest, and every neighbour tied with the k-th."""

import itertools

import numpy as np

from foil_addon.core.model.obstacles import neighbour_strings

CUBE = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def _lengths(points, strings):
    return np.round(np.linalg.norm(points[strings[:, 0]] - points[strings[:, 1]], axis=1), 6)


def test_neighbours_tied_with_the_kth_are_all_strung():
    # Each corner has 3 neighbours at 2 and 3 at 2.83: with k = 4 the cut falls among the second
    # three, so all of them are taken: the 12 edges and the 12 face diagonals, no space diagonal.
    strings = neighbour_strings(CUBE, k=4)
    lengths = _lengths(CUBE, strings)
    assert len(strings) == 24
    assert sorted(set(lengths)) == [2.0, round(2 * np.sqrt(2), 6)]


def test_the_strings_of_a_symmetric_cloud_are_the_same_at_any_scale():
    ref = neighbour_strings(CUBE, k=4)
    for scale in (1e-3, 1e3, 7.3e-5):
        np.testing.assert_array_equal(neighbour_strings(CUBE * scale + 7.0 * scale, k=4), ref)


def test_without_ties_the_strings_are_the_k_nearest():
    rng = np.random.default_rng(2)
    points = rng.normal(size=(300, 3))
    strings = neighbour_strings(points, k=6)
    gaps = np.linalg.norm(points[:, None] - points[None], axis=2)
    nearest = np.argsort(gaps, axis=1)[:, 1:7]
    expected = {tuple(sorted((i, int(j)))) for i in range(300) for j in nearest[i]}
    assert {tuple(s) for s in strings} == expected
