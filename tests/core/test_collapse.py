"""Edge collapses in fins: a closed manifold of the same genus, a linear map for the history, and
no collapse that would fold or cross a recorded frame."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from foil_addon.core import FoilParams, FoilSimulation
from foil_testkit import clouds
from foil_addon.core.remesh import collapse
from foil_addon.core.geometry.intersect import has_self_intersection
from foil_addon.core.geometry.mesh import Topology, vertex_faces
from foil_testkit.testshapes import icosphere, signed_volume
from foil_addon.core.geometry.topology import edge_topology
from foil_addon.core.geometry.winding import winding_numbers_exact
from foil_addon.core.guards.containment import Containment


def pillow():
    """An icosphere pressed flat: two sheets back to back, as in a fin."""
    V, F = icosphere(3)
    return V * np.array([1.0, 1.0, 0.3]), F


def merged_pairs(merge):
    """(k, 2) the two old vertices of each merged row."""
    two = np.flatnonzero(np.diff(merge.indptr) == 2)
    return merge[two].indices.reshape(-1, 2)


def run(V, F, fin=None, fixed=None, max_degree=9, limit=10.0, history=None, crowded=None):
    n = len(V)
    fin = np.ones(n, dtype=bool) if fin is None else fin
    fixed = np.zeros(n, dtype=bool) if fixed is None else fixed
    return collapse.collapse_fin_edges(V, Topology.from_faces(F, n), fin, fixed, max_degree,
                                       limit, history, crowded)


def test_collapses_leave_a_closed_oriented_manifold_of_genus_0_and_a_linear_map():
    V, F = pillow()
    out = run(V, F)
    assert out is not None
    k = len(V) - len(out.kept)
    assert k > 10 and len(out.faces) == len(F) - 2 * k
    topo = edge_topology(out.faces)
    assert topo.valid_closed_manifold and topo.genus == 0
    W = out.merge @ V
    assert signed_volume(W, out.faces) > 0          # still facing out
    assert np.allclose(np.asarray(out.merge.sum(axis=1)).ravel(), 1.0)
    pairs = merged_pairs(out.merge)
    assert len(pairs) == k and np.allclose(out.merge[np.diff(out.merge.indptr) == 2].data, 0.5)
    adjacency = Topology.from_faces(F, len(V)).adjacency
    assert (np.asarray(adjacency[pairs[:, 0], pairs[:, 1]]).ravel() == 1).all()   # edges
    # Independent: no two collapses have ends within a ring of each other.
    ends = pairs.ravel()
    owner = np.repeat(np.arange(k), 2)
    near = adjacency[ends][:, ends].tocoo()
    assert (owner[near.row] == owner[near.col]).all()
    assert Topology.from_faces(out.faces, len(W)).degree.max() <= 9


def test_only_free_fin_vertices_are_merged():
    V, F = pillow()
    rng = np.random.default_rng(3)
    fin = V[:, 0] > 0.0
    fixed = rng.random(len(V)) < 0.3
    out = run(V, F, fin, fixed)
    pairs = merged_pairs(out.merge)
    assert len(pairs) > 0
    assert fin[pairs].all() and not fixed[pairs].any()
    assert np.isin(np.flatnonzero(fixed), out.kept).all()


def test_only_edges_shorter_than_the_limit_are_collapsed():
    V, F = pillow()
    edges = Topology.from_faces(F, len(V)).edges
    length = np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1)
    assert run(V, F, limit=length.min()) is None
    limit = np.median(length)
    pairs = merged_pairs(run(V, F, limit=limit).merge)
    assert len(pairs) > 0
    assert (np.linalg.norm(V[pairs[:, 0]] - V[pairs[:, 1]], axis=1) < limit).all()


def test_the_degree_cap_holds():
    V, F = pillow()
    out = run(V, F, max_degree=7)
    assert Topology.from_faces(out.faces, len(out.kept)).degree.max() <= 7
    assert run(V, F, max_degree=6) is None      # 6 + 6 - 4 = 8 > 6 for every edge here


def test_the_link_condition_refuses_ends_with_three_shared_neighbours():
    V, F = icosphere(1)
    a, b, c = F[0]
    v = len(V)
    V = np.vstack([V, V[F[0]].mean(axis=0)])
    F = np.vstack([F[1:], [[a, b, v], [b, c, v], [c, a, v]]])      # a vertex inside face 0
    adjacency = Topology.from_faces(F, len(V)).adjacency
    ok = collapse.link_condition(adjacency, np.array([a, a]), np.array([b, v]))
    assert ok.tolist() == [False, True]      # a-b share c, v and their other corner


def one_edge(V, F):
    """A fin mask of the two ends of one edge, and those ends."""
    p, q = Topology.from_faces(F, len(V)).edges[0]
    fin = np.zeros(len(V), dtype=bool)
    fin[[p, q]] = True
    return fin, p, q


def test_a_collapse_that_would_turn_a_face_over_in_a_recorded_frame_is_refused():
    V, F = icosphere(2)
    fin, p, q = one_edge(V, F)
    crowded = np.zeros(len(V), dtype=bool)
    assert run(V, F, fin, history=lambda ids: iter([V[ids]]), crowded=crowded) is not None
    beyond = V.copy()
    beyond[p] = V[q] + 3.0 * (V[q] - V[p])   # merged, p and q would lie past q's far neighbours
    frames = lambda ids: iter([V[ids], beyond[ids]])
    assert run(V, F, fin, history=frames, crowded=crowded) is None


def test_a_collapse_that_would_cross_another_sheet_in_a_recorded_frame_is_refused():
    V, F = icosphere(2)
    fin, p, q = one_edge(V, F)
    far = int(np.argmin(V @ V[p]))               # across the sphere
    crowded = np.zeros(len(V), dtype=bool)
    crowded[far] = True
    poked = V.copy()
    poked[far] = 0.5 * (V[p] + V[q]) + 0.05 * V[p]   # its faces reach through the merged vertex
    assert run(V, F, fin, history=lambda ids: iter([V[ids]]), crowded=crowded) is not None
    frames = lambda ids: iter([V[ids], poked[ids]])
    assert run(V, F, fin, history=frames, crowded=crowded) is None


@pytest.mark.parametrize("seed", [2, 3])
def test_a_round_after_take_backs_tests_only_the_faces_they_restore(seed, monkeypatch):
    """Collapses judged again once others were taken back get the verdicts a full test gives:
    their own faces and all the others are as before, so only the pairs with the restored
    faces are tested. A jittered frame takes some back, and some then fail only against the
    faces those restore (three rounds or more)."""
    V, F = pillow()
    jitter = V + np.random.default_rng(seed).normal(scale=0.05, size=V.shape)
    frames = lambda ids: iter([V[ids], jitter[ids]])
    crowded = np.ones(len(V), dtype=bool)
    quick = run(V, F, history=frames, crowded=crowded)
    fails, crossing, rounds = collapse._fails_in_frames, collapse.crossing_faces, []

    def everything(history, out, source, changed, crowded, restored=None):
        rounds.append(restored is not None)
        return fails(history, out, source, changed, crowded)

    monkeypatch.setattr(collapse, "_fails_in_frames", everything)
    monkeypatch.setattr(collapse, "crossing_faces", lambda V, F, faces, others=None:
                        crossing(V, F, faces))
    full = run(V, F, history=frames, crowded=crowded)
    assert len(rounds) >= 3 and quick is not None
    assert np.array_equal(quick.faces, full.faces) and np.array_equal(quick.kept, full.kept)
    assert (quick.merge != full.merge).nnz == 0


@pytest.fixture(scope="module")
def torus_with_a_web():
    """A 2k torus: a genus-0 foil spans its hole with two sheets back to back, and collapses
    some of their crumpled edges."""
    sim = FoilSimulation(clouds.torus(n=2000, seed=7).points, FoilParams())
    for _ in sim.steps():
        pass
    return sim, sim.result()


def test_a_wrap_with_collapses_keeps_every_frame_valid(torus_with_a_web):
    sim, result = torus_with_a_web
    assert result.collapses == sim.collapses > 0
    topo = edge_topology(result.faces)
    assert topo.valid_closed_manifold and topo.genus == 0
    assert not has_self_intersection(result.vertices, result.faces)
    assert not any(has_self_intersection(frame.astype(np.float64), result.faces)
                   for frame in result.frames)
    np.testing.assert_allclose(result.frames[-1], result.vertices, atol=1e-5)


def test_the_flips_skip_no_frame_test_across_a_collapse(torus_with_a_web):
    """A quad inside one face of a coarser frame needs no frame test (``flips._inside_one_face``)
    only while the current faces, seen in that frame, lie in its faces: a collapse moves the
    surface, so frames from before one must offer no supports."""
    sim, _ = torus_with_a_web
    maps = sim.recorder.prolongations
    last_collapse = max(s for s, op in enumerate(maps) if op.shape[0] < op.shape[1])
    stages = [stage for stage, _ in sim.recorder.frames]
    assert min(stages) <= last_collapse < sim.stage
    supports = sim._supports(np.arange(len(sim.x)))
    for stage, support in zip(stages, supports):
        assert (support is None) == (stage <= last_collapse or stage == sim.stage), stage


def test_no_collapse_when_off():
    points = clouds.torus(n=2000, seed=7).points
    sim = FoilSimulation(points, FoilParams(collapse_length=0.0, max_iterations=120))
    for _ in sim.steps():
        pass
    assert sim.collapses == 0 and sim.result().collapses == 0


def test_only_points_in_the_zone_boxes_change_sides_in_a_collapse():
    """``zone_boxes`` hold the faces a round of collapses removes and those it makes, so a point
    outside every box keeps its side and its reading: the round is judged on the points in them
    (``TopologyChanges._collapse_fins``), and the counts match a survey of every point."""
    V, F = pillow()
    topo = Topology.from_faces(F, len(V))
    out = run(V, F)
    W, pairs = out.merge @ V, merged_pairs(out.merge)
    merged = np.flatnonzero(np.diff(out.merge.indptr) == 2)
    pad = 1e-4
    lo, hi = collapse.zone_boxes(V, topo.adjacency, out.merge, pad)
    assert len(lo) == len(pairs) > 10

    def inside(points, k):
        return ((points >= lo[k]) & (points <= hi[k])).all()

    for k, (p, q) in enumerate(pairs):
        assert inside(V[F[(F == p).any(axis=1) | (F == q).any(axis=1)]].reshape(-1, 3), k)
        assert inside(W[out.faces[(out.faces == merged[k]).any(axis=1)]].reshape(-1, 3), k)
    rng = np.random.default_rng(4)
    points = rng.uniform(V.min(axis=0), V.max(axis=0), size=(4000, 3))
    before = winding_numbers_exact(V, F, points) > 0.5
    after = winding_numbers_exact(W, out.faces, points) > 0.5
    boxed = np.zeros(len(points), dtype=bool)
    for k in range(len(lo)):
        boxed |= ((points >= lo[k]) & (points <= hi[k])).all(axis=1)
    assert (before != after).any() and not (before != after)[~boxed].any()
    guard = Containment(points, allowance=pad / 2)
    near = collapse.points_in_boxes(cKDTree(points), lo, hi)
    assert set(np.flatnonzero(boxed)) <= set(near)
    guard.enter_level(topo, vertex_faces(topo), V)
    outside_before = guard.depth < -guard.allowance
    assert guard.outside_among(V, near) == np.count_nonzero(outside_before[near])
    new_topo = Topology.from_faces(out.faces, len(W))
    guard.enter_level(new_topo, vertex_faces(new_topo), W)
    outside_after = guard.depth < -guard.allowance
    assert guard.outside_among(W, near) == np.count_nonzero(outside_after[near])
    rest = np.setdiff1d(np.arange(len(points)), near)
    np.testing.assert_array_equal(outside_before[rest], outside_after[rest])


def test_a_round_of_collapses_that_lets_a_point_out_is_taken_back(monkeypatch):
    """A round whose points around it read more outside after it than before is taken back
    whole: with every round read so, the 2k torus collapses nothing and stays valid."""
    real = Containment.outside_among
    calls = []

    def worse_after(self, x, ids):
        """Each round reads its points before and after it: one more outside after."""
        calls.append(len(ids))
        return real(self, x, ids) + (len(calls) % 2 == 0)

    monkeypatch.setattr(Containment, "outside_among", worse_after)
    sim = FoilSimulation(clouds.torus(n=2000, seed=7).points, FoilParams())
    for _ in sim.steps():
        pass
    result = sim.result()
    assert calls and sim.collapses == 0 and result.converged
    assert not has_self_intersection(result.vertices, result.faces)
    assert not result.unguarded.any()
