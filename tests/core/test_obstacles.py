"""The strings between neighbouring points: the k nearest, ties at the k-th taken by index."""

import itertools

import numpy as np

from foil_addon.core.model.obstacles import neighbour_strings

CUBE = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def _lengths(points, strings):
    return np.round(np.linalg.norm(points[strings[:, 0]] - points[strings[:, 1]], axis=1), 6)


def test_neighbours_tied_at_the_kth_are_taken_by_index():
    # Each corner has 3 neighbours at 2 and 3 at 2.83: with k = 4 the cut falls among the second
    # three, and the one of lowest index is taken.
    strings = {tuple(s) for s in neighbour_strings(CUBE, k=4)}
    gaps = np.round(np.linalg.norm(CUBE[:, None] - CUBE[None], axis=2), 6)
    for i in range(len(CUBE)):
        edges = np.flatnonzero(gaps[i] == 2.0)
        diagonal = np.flatnonzero(gaps[i] == round(2 * np.sqrt(2), 6)).min()
        for j in (*edges, diagonal):
            assert tuple(sorted((i, int(j)))) in strings
    assert not any(gaps[i, j] > 2.9 for i, j in strings)       # no space diagonal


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
