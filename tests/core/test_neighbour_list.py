"""The neighbour lists answer as the k-d tree does, however the vertices move."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from foil_addon.core.geometry.neighbour_list import NeighbourList


def _same(lists, tree, x, rows, k, bound):
    dist, idx = lists.query(x, rows, k, bound)
    want_d, want_i = tree.query(x[rows], k=k, distance_upper_bound=bound)
    want_d, want_i = want_d.reshape(len(rows), -1), want_i.reshape(len(rows), -1)
    order = np.argsort(dist, axis=1, kind="stable")
    got_d, got_i = np.take_along_axis(dist, order, 1), np.take_along_axis(idx, order, 1)
    np.testing.assert_allclose(got_d, want_d, rtol=1e-12, atol=0)
    found = np.isfinite(want_d)
    np.testing.assert_array_equal(got_i[found], want_i[found])
    assert (got_i[~found] == len(tree.data)).all()


def _wandering(seed, n_points, n_vertices, spread, steps, share, small, far, far_every):
    """(tree, lists, x, rows) at each step of vertices that wander among random points: steps
    of ``small``, every ``far_every``-th of ``far``, a random ``share`` of them queried."""
    rng = np.random.default_rng(seed)
    tree = cKDTree(rng.uniform(-1, 1, (n_points, 3)))
    lists = NeighbourList(tree, 32, 0.05)
    x = rng.uniform(-spread, spread, (n_vertices, 3))
    for step in range(steps):
        yield tree, lists, x, np.flatnonzero(rng.random(len(x)) < share)
        x = x + rng.normal(scale=small if step % far_every else far, size=x.shape)


@pytest.mark.parametrize("k, bound", [(16, 0.3), (1, 0.05), (4, 0.12)])
def test_lists_give_the_trees_answer_while_vertices_wander(k, bound):
    for tree, lists, x, rows in _wandering(3, 3000, 400, 1.0, 25, 0.8, 0.01, 0.08, 5):
        _same(lists, tree, x, rows, k, bound)
    assert lists.builds < 25 * len(x)     # the lists were reused, not rebuilt every query


def test_a_changing_vertex_count():
    rng = np.random.default_rng(4)
    points = rng.uniform(-1, 1, (2000, 3))
    tree = cKDTree(points)
    lists = NeighbourList(tree, 32, 0.05)
    x = rng.uniform(-1, 1, (300, 3))
    for n in (300, 340, 250, 250):       # remeshes add and remove vertices
        x = np.vstack([x, rng.uniform(-1, 1, (max(n - len(x), 0), 3))])[:n]
        _same(lists, tree, x, np.arange(n), 1, 0.08)
        _same(lists, tree, x, np.arange(n), 16, 0.25)
        x = x + rng.normal(scale=0.02, size=x.shape)


def test_a_list_full_of_ties_falls_back_to_the_tree():
    points = np.vstack([np.eye(3), -np.eye(3), [[5.0, 5.0, 5.0]]])   # six at distance 1
    tree = cKDTree(points)
    lists = NeighbourList(tree, 3, 0.5)
    x = np.zeros((1, 3))
    dist, idx = lists.query(x, np.array([0]), 2, 2.0)
    np.testing.assert_allclose(np.sort(dist[0]), [1.0, 1.0])
    assert set(idx[0]) <= set(range(6))


def test_any_within_is_the_tree_s_answer():
    for tree, lists, x, rows in _wandering(5, 2000, 500, 1.2, 20, 0.7, 0.02, 0.2, 4):
        near = lists.any_within(x, rows, 0.1)
        want = np.isfinite(tree.query(x[rows], k=1, distance_upper_bound=0.1)[0])
        np.testing.assert_array_equal(near, want)
        assert 0 < near.sum() < len(rows)
