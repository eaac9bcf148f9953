"""Splits of stretched edges: the same surface on more vertices, a linear map for the history."""

import numpy as np
import pytest

from foil_addon.core import FoilParams, FoilSimulation, topology_changes
from foil_testkit import clouds
from foil_addon.core.geometry import quality
from foil_addon.core.remesh import refine
from foil_addon.core.geometry.intersect import has_self_intersection
from foil_addon.core.model.levels import (COARSE_SPLIT_ROUNDS, SPLIT_DEGREE, SPLIT_GROWTH, Level,
                                          planned_vertices)
from foil_addon.core.geometry.mesh import Topology, face_normals_areas
from foil_testkit.testshapes import icosphere, signed_volume
from foil_addon.core.geometry.topology import edge_topology


def stretched_sphere():
    """An icosphere pulled to twice its length along x: the edges near the poles of x stretch."""
    V, F = icosphere(2)
    return V * np.array([2.0, 1.0, 1.0]), F


def split(V, F, limit, max_degree=SPLIT_DEGREE, budget=10**6):
    degree = Topology.from_faces(F, len(V)).degree
    return refine.split_long_edges(V, F, degree, limit, max_degree, budget)


def mean_edge(V, F):
    e = Topology.from_faces(F, len(V)).edges
    return float(np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1).mean())


def test_splits_keep_the_surface_a_closed_oriented_manifold_where_it_was():
    V, F = stretched_sphere()
    faces, prolong = split(V, F, 1.2 * mean_edge(V, F))
    W = prolong @ V
    k = len(W) - len(V)
    assert k > 0 and len(faces) == len(F) + 2 * k
    assert edge_topology(faces).valid_closed_manifold and edge_topology(faces).genus == 0
    # The same surface: every new vertex is the midpoint of an old edge, the old ones stay, and
    # the halves cover the old faces (same area, same volume).
    np.testing.assert_array_equal(W[:len(V)], V)
    assert np.isclose(signed_volume(W, faces), signed_volume(V, F), rtol=1e-12)
    _, area_old = face_normals_areas(V, F)
    _, area_new = face_normals_areas(W, faces)
    assert np.isclose(area_new.sum(), area_old.sum(), rtol=1e-12)
    rows = prolong[len(V):]
    assert (np.diff(rows.indptr) == 2).all() and np.allclose(rows.data, 0.5)
    old_edges = {tuple(e) for e in Topology.from_faces(F, len(V)).edges}
    pairs = np.sort(rows.indices.reshape(-1, 2), axis=1)
    assert all(tuple(p) in old_edges for p in pairs)


def test_only_edges_longer_than_the_limit_are_split_the_longest_first_and_no_face_twice():
    V, F = stretched_sphere()
    limit = 1.2 * mean_edge(V, F)
    faces, prolong = split(V, F, limit)
    pairs = prolong[len(V):].indices.reshape(-1, 2)
    lengths = np.linalg.norm(V[pairs[:, 0]] - V[pairs[:, 1]], axis=1)
    assert (lengths > limit).all()
    # No face split twice in one call: each old face became at most two.
    old = {frozenset(f) for f in F}
    kept = sum(frozenset(f) in old for f in faces)
    assert kept == len(F) - 2 * len(pairs)
    e = Topology.from_faces(F, len(V)).edges
    all_lengths = np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1)
    assert lengths.max() == pytest.approx(all_lengths.max())
    assert split(V, F, all_lengths.max() * 1.01) is None


def test_splits_respect_the_degree_cap_and_the_budget():
    V, F = stretched_sphere()
    limit = 1.05 * mean_edge(V, F)
    before = Topology.from_faces(F, len(V)).degree
    cap = int(before.max()) + 1
    faces, prolong = split(V, F, limit, max_degree=cap)
    after = Topology.from_faces(faces, prolong.shape[0]).degree
    assert after.max() <= cap
    unlimited = split(V, F, limit, max_degree=100)[1].shape[0] - len(V)
    assert prolong.shape[0] - len(V) < unlimited      # the cap did hold some back
    three = split(V, F, limit, budget=3)[1]
    assert three.shape[0] - len(V) == 3
    assert split(V, F, limit, budget=0) is None


def test_split_degree_keeps_a_users_explicit_euler_step_under_the_cfl_bound():
    V, F = icosphere(2)
    topo = Topology.from_faces(F, len(V))

    class R:   # the Resolved fields ``split_degree`` reads
        integrator, stiffness, mass, time_step = "euler", 1.0, 1.0, 0.48

    level = Level.__new__(Level)
    level.topo, level.dt = topo, 0.48
    allowed = level.split_degree(R)
    # omega_max^2 = 2 k D / m (Gershgorin, k_ij / L_ij = k): dt <= 2 / omega_max at degree D.
    assert topo.degree.max() < allowed < SPLIT_DEGREE
    assert 0.48 <= 2.0 / np.sqrt(2.0 * allowed) and 0.48 > 2.0 / np.sqrt(2.0 * (allowed + 1))
    R.integrator = "semi-implicit"
    assert level.split_degree(R) == max(SPLIT_DEGREE, int(topo.degree.max()))


@pytest.fixture(scope="module")
def notch_run():
    """An L prism wrapped by a foil coarser than its points: the foil stretches into the notch
    (no fin collapses: they move the surface, and this checks what the splits keep). Returns the finished simulation, its result, and the enclosed volume at every iteration (no
    final edge flips: they move the surface a little)."""
    points = clouds.l_prism(2000, seed=0).points
    sim = FoilSimulation(points, FoilParams(target_vertices=642, max_frames=4000, edge_flips=False,
                                            collapse_length=0.0))
    volumes = {0: signed_volume(sim.positions, sim.faces)}
    for info in sim.steps():
        volumes[info.iteration] = signed_volume(sim.positions, sim.faces)
    return sim, sim.result(), volumes


def test_a_stretched_foil_is_split_and_the_history_reaches_the_final_mesh(notch_run):
    sim, result, volumes = notch_run
    planned = planned_vertices(sim.plan, sim.plan.subdivisions)
    assert sim.splits > 0 and len(result.vertices) == planned + sim.splits
    assert len(result.vertices) <= SPLIT_GROWTH * planned
    assert result.converged, result.message
    # Splits and subdivisions keep the surface where it was, so each recorded frame drawn with the
    # final faces encloses the volume the foil had at that iteration (a wrong map would not).
    for frame, iteration in zip(result.frames, result.stats["iteration"]):
        assert signed_volume(frame, result.faces) == pytest.approx(volumes[iteration], rel=1e-5)
    np.testing.assert_allclose(result.frames[-1], result.vertices, atol=1e-5)


def test_every_frame_of_a_split_foil_is_free_of_self_intersection(notch_run):
    _, result, _ = notch_run
    assert edge_topology(result.faces).valid_closed_manifold
    for frame in result.frames[::5]:
        assert not has_self_intersection(frame.astype(float), result.faces)
        assert not quality.degenerate_faces(frame, result.faces).any()


def test_without_splits_the_foil_keeps_its_planned_vertices():
    points = clouds.l_prism(2000, seed=0).points
    p = FoilParams(target_vertices=642, split_length=0.0, max_iterations=60)
    sim = FoilSimulation(points, p)
    for _ in sim.steps():
        pass
    assert sim.splits == 0
    assert len(sim.positions) == planned_vertices(sim.plan, sim.level_index)


def test_edges_with_both_ends_kept_out_are_not_split():
    V, F = stretched_sphere()
    limit = 1.2 * mean_edge(V, F)
    degree = Topology.from_faces(F, len(V)).degree
    everything = np.ones(len(V), dtype=bool)
    assert refine.split_long_edges(V, F, degree, limit, SPLIT_DEGREE, 10**6, everything) is None
    half = V[:, 0] > 0
    faces, prolong = refine.split_long_edges(V, F, degree, limit, SPLIT_DEGREE, 10**6, half)
    pairs = prolong[len(V):].indices.reshape(-1, 2)
    assert len(pairs) > 0 and not half[pairs].all(axis=1).any()


def test_a_coarse_checkpoint_splits_in_rounds(monkeypatch):
    """A round splits an edge only where it is the longest of both its faces; the next rounds of
    the same checkpoint split the stretched edges it left beside those."""
    points = clouds.l_prism(2000, seed=0).points
    first = {}
    for rounds in (1, COARSE_SPLIT_ROUNDS):
        monkeypatch.setattr(topology_changes, "COARSE_SPLIT_ROUNDS", rounds)
        sim = FoilSimulation(points)
        while sim.splits == 0 and sim.level_index == 0:
            sim.step()
        assert sim.level_index == 0
        first[rounds] = (sim.iteration, sim.splits)
    assert first[1][0] == first[COARSE_SPLIT_ROUNDS][0]      # the same checkpoint
    assert first[COARSE_SPLIT_ROUNDS][1] > first[1][1] > 0
