"""A fan that covers the plane around its vertex once lets the exact test skip the faces sharing
only that vertex; a fan that winds twice, an open fan past a turn, or a folded one must not."""

import numpy as np

from foil_testkit.testshapes import icosphere
from foil_addon.core.geometry.fans import single_sheet_fans
from foil_addon.core.geometry.intersect import candidate_chunks, pairs_intersect, self_intersections


def _fan(angles, heights, closed: bool):
    """Vertex 0 at the origin, its neighbours on the unit circle at ``angles`` and ``heights``,
    a face between each two in a row (and from the last back to the first if ``closed``)."""
    ring = np.stack([np.cos(angles), np.sin(angles), heights], axis=1)
    V = np.vstack([[0.0, 0.0, 0.0], ring])
    k = len(angles)
    F = [[0, i + 1, (i + 1) % k + 1] for i in range(k if closed else k - 1)]
    return V, np.array(F)


def _every_pair(F):
    i, j = np.triu_indices(len(F), 1)
    return np.stack([i, j], axis=1)


def test_a_smooth_closed_mesh_is_one_sheet_everywhere():
    V, F = icosphere(3)
    assert single_sheet_fans(V, F).all()


def test_a_fan_that_winds_twice_is_not_and_its_crossing_is_found():
    # Ten faces of 72 degrees each: two turns. Faces i and i + 5 lie over the same sector, one
    # rising where the other falls, so they cross beyond the shared vertex.
    V, F = _fan(np.radians(72.0 * np.arange(10)), (-1.0) ** np.arange(10), closed=True)
    assert not single_sheet_fans(V, F)[0]
    pairs = _every_pair(F)
    reference = pairs_intersect(V, F, pairs)
    assert reference[(pairs[:, 1] - pairs[:, 0]) == 5].all()
    found = {tuple(p) for p in self_intersections(V, F).tolist()}
    assert found == {tuple(p) for p in pairs[reference].tolist()}


def test_an_open_fan_past_a_turn_is_not():
    # Seven faces of 60 degrees: 420 in all (under 3 pi, so only the open link tells), the first
    # and the last over the same sector, crossing.
    heights = np.array([1.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 1.0])
    V, F = _fan(np.radians(60.0 * np.arange(8)), heights, closed=False)
    assert not single_sheet_fans(V, F)[0]
    assert [0, 6] in self_intersections(V, F).tolist()


def test_a_fan_with_a_face_turned_over_is_not():
    angles = np.radians(60.0 * np.arange(6))
    V, F = _fan(angles, np.zeros(6), closed=True)
    assert single_sheet_fans(V, F)[0]
    V[2, :2] = np.cos(np.radians(-20.0)), np.sin(np.radians(-20.0))  # back past the first
    assert not single_sheet_fans(V, F)[0]


def test_verdicts_with_and_without_the_fans_agree_on_a_crumpled_sphere():
    """The filter only says "apart" where the exact test does: a sphere crumpled until many fans
    fold, every candidate pair judged both ways."""
    V, F = icosphere(3)
    V = V + np.random.default_rng(5).normal(0.0, 0.06, V.shape)
    sheet = single_sheet_fans(V, F)
    assert 0.05 < (~sheet).mean() < 0.95
    pairs = np.concatenate(list(candidate_chunks(V, F)))
    shared = (F[pairs[:, 0]][:, :, None] == F[pairs[:, 1]][:, None, :]).any(axis=2).sum(axis=1)
    plain = pairs_intersect(V, F, pairs)
    assert plain[shared == 1].any()          # some faces meeting at one vertex do cross
    assert np.array_equal(pairs_intersect(V, F, pairs, sheet), plain)


def test_fans_looked_at_only_where_asked_are_those_of_the_whole_mesh():
    V, F = icosphere(2)
    V = V + np.random.default_rng(2).normal(0.0, 0.08, V.shape)
    whole = single_sheet_fans(V, F)
    at = np.arange(0, len(V), 3)
    local = single_sheet_fans(V, F, at)
    assert np.array_equal(local[at], whole[at])
    assert not np.delete(local, at).any()
    assert whole[at].any() and not whole[at].all()
