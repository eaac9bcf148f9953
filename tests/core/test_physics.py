"""The paper's pieces, each on its own: sphere, forces, CFL bound, Appendix A, subdivision."""

import numpy as np
import pytest

from scipy.sparse.csgraph import shortest_path

from foil_addon.core.model import forces, integrate
from foil_addon.core.constraints.contact import tangential_smoothing
from foil_addon.core.geometry.topology import unique_edges
from foil_addon.core.geometry.mesh import (Topology, enclosed_volume, subdivide_midpoint,
                                  vertex_normals)
from foil_addon.core.model.sphere import fibonacci_sphere, initial_foil
from foil_addon.core.geometry.topology import edge_topology


def sphere_topo(n=200, radius=1.0):
    x, faces = initial_foil(n, np.zeros(3), radius)
    return x, Topology.from_faces(faces, n)


def test_fibonacci_lattice_follows_the_paper_formula():
    n = 50
    unit = fibonacci_sphere(n)
    i = 7
    phi = np.arccos(1 - 2 * (i + 0.5) / n)
    theta = np.pi * (1 + np.sqrt(5)) * i
    expected = [np.sin(phi) * np.cos(theta), np.sin(phi) * np.sin(theta), np.cos(phi)]
    np.testing.assert_allclose(unit[i], expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=1), 1.0)


def test_initial_foil_is_a_closed_outward_sphere():
    x, topo = sphere_topo(300, radius=2.0)
    top = edge_topology(topo.faces)
    assert top.valid_closed_manifold and top.genus == 0
    assert enclosed_volume(x, topo.faces) > 0.9 * 4 / 3 * np.pi * 8


def test_pressure_is_p_n_area_over_3_and_contracts():
    x, topo = sphere_topo()
    f = forces.pressure_forces(x, topo, pressure=2.0)
    a, b, c = x[topo.faces[0]]
    assert np.all(np.einsum("ij,ij->i", f, x) < 0)            # inward everywhere
    area_total = 0.5 * np.linalg.norm(np.cross(x[topo.faces[:, 1]] - x[topo.faces[:, 0]],
                                               x[topo.faces[:, 2]] - x[topo.faces[:, 0]]), axis=1).sum()
    # Total magnitude: sum over faces of p A (each face gives p A / 3 to three vertices).
    radial = -np.einsum("ij,ij->i", f, x / np.linalg.norm(x, axis=1)[:, None]).sum()
    assert radial == pytest.approx(2.0 * area_total, rel=0.02)


def test_springs_follow_hooke_with_rest_length():
    x = np.array([[0.0, 0, 0], [2.0, 0, 0], [0, 3.0, 0]])
    topo = Topology.from_faces(np.array([[0, 1, 2]]), 3)
    rest = np.ones(len(topo.edges))
    k = np.full(len(topo.edges), 5.0)
    f = forces.spring_forces(x, topo, rest, k)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-12)       # internal forces balance
    # Edge 0-1: |d| = 2, L = 1 -> magnitude k (2 - 1) / 1 = 5 along +x on vertex 0; edge 0-2 adds 10 along +y.
    np.testing.assert_allclose(f[0], [5.0, 10.0, 0.0])


def test_spring_forces_are_minus_the_energy_gradient():
    x, topo = sphere_topo(80)
    rng = np.random.default_rng(1)
    x = x + 0.05 * rng.normal(size=x.shape)
    rest = np.full(len(topo.edges), 0.3)
    k = rng.uniform(0.5, 2.0, len(topo.edges))
    f = forces.spring_forces(x, topo, rest, k)
    h = 1e-6
    for vertex, axis in [(3, 0), (17, 2), (40, 1)]:
        xp, xm = x.copy(), x.copy()
        xp[vertex, axis] += h
        xm[vertex, axis] -= h
        grad = (forces.spring_energy(xp, topo, rest, k) - forces.spring_energy(xm, topo, rest, k)) / (2 * h)
        assert f[vertex, axis] == pytest.approx(-grad, rel=1e-5, abs=1e-8)


def test_tension_only_springs_pull_but_never_push():
    # Edge 0-1 stretched (|d| = 2 > L = 1.5), edge 0-2 compressed (|d| = 1 < L), edge 1-2 stretched.
    x = np.array([[0.0, 0, 0], [2.0, 0, 0], [0, 1.0, 0]])
    topo = Topology.from_faces(np.array([[0, 1, 2]]), 3)
    rest = np.full(len(topo.edges), 1.5)
    k = np.full(len(topo.edges), 3.0)
    two_way = forces.spring_forces(x, topo, rest, k)
    slack = forces.spring_forces(x, topo, rest, k, tension_only=True)
    assert two_way[2, 1] > 0                        # Hooke: the short edge pushes vertex 2 away
    # Only the stretched edges act: vertex 2 is pulled towards vertex 1, not pushed up by 0-2.
    pull_12 = 3.0 * (np.sqrt(5.0) - 1.5) / 1.5 * (x[1] - x[2]) / np.sqrt(5.0)
    np.testing.assert_allclose(slack[2], pull_12)
    np.testing.assert_allclose(slack.sum(axis=0), 0.0, atol=1e-12)
    assert forces.spring_energy(x * 0.5, topo, rest, k, tension_only=True) == 0.0   # all slack


@pytest.mark.parametrize("tension_only", [False, True])
def test_spring_forces_are_minus_the_energy_gradient_with_slack_springs(tension_only):
    x, topo = sphere_topo(80)
    x = x + 0.05 * np.random.default_rng(3).normal(size=x.shape)
    length = np.linalg.norm(x[topo.edges[:, 1]] - x[topo.edges[:, 0]], axis=1)
    rest = np.full(len(topo.edges), float(np.median(length)))     # half the springs slack
    k = np.full(len(topo.edges), 2.0)
    f = forces.spring_forces(x, topo, rest, k, tension_only)
    h = 1e-6
    for vertex, axis in [(3, 0), (17, 2), (40, 1)]:
        xp, xm = x.copy(), x.copy()
        xp[vertex, axis] += h
        xm[vertex, axis] -= h
        grad = (forces.spring_energy(xp, topo, rest, k, tension_only)
                - forces.spring_energy(xm, topo, rest, k, tension_only)) / (2 * h)
        assert f[vertex, axis] == pytest.approx(-grad, rel=1e-5, abs=1e-8)


def test_gershgorin_bound_is_above_the_true_highest_frequency():
    x, topo = sphere_topo(120)
    rest = np.full(len(topo.edges), 0.2)
    k = np.full(len(topo.edges), 3.0)
    bound = forces.omega_max(topo, rest, k, mass=2.0)
    lap = integrate.spring_laplacian(topo.edge_incidence, k / rest).toarray()
    true = np.sqrt(np.linalg.eigvalsh(lap).max() / 2.0)
    assert true <= bound <= 2.5 * true


def test_explicit_euler_is_the_paper_update_velocity_then_position():
    v = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    f = np.array([[2.0, 0, 0], [0, 0, 4.0]])
    free = np.array([True, False])
    out = integrate.explicit_euler(v, f, free, mass=2.0, damping=0.5, dt=0.1)
    np.testing.assert_allclose(out[0], [1.0 + 0.1 * (2.0 - 0.5) / 2.0, 0, 0])
    np.testing.assert_allclose(out[1], 0.0)          # fixed vertices do not move


def test_semi_implicit_matches_explicit_for_tiny_steps_and_holds_pins():
    x, topo = sphere_topo(60)
    rng = np.random.default_rng(2)
    v = rng.normal(size=x.shape)
    f = rng.normal(size=x.shape)
    free = np.ones(len(x), bool)
    free[:5] = False
    K = integrate.spring_laplacian(topo.edge_incidence, np.ones(len(topo.edges)))
    dt = 1e-5
    a = integrate.semi_implicit(v, f, free, 1.0, 0.3, dt, K)
    b = integrate.explicit_euler(v, f, free, 1.0, 0.3, dt)
    np.testing.assert_allclose(a, b, atol=1e-6)
    assert np.all(a[:5] == 0)


def test_stiffness_decays_with_distance_from_fixed_vertices_appendix_a():
    x, topo = sphere_topo(200)
    fixed = np.zeros(len(x), bool)
    fixed[0] = True
    decay = forces.stiffness_decay(x, topo, fixed, spacing=0.1, strength=2.0, radius=10.0)
    near = np.flatnonzero((topo.edges == 0).any(axis=1))
    assert decay[near].min() > decay.min()
    r = np.linalg.norm(x - x[0], axis=1)
    edge_r = 0.5 * (r[topo.edges[:, 0]] + r[topo.edges[:, 1]])
    np.testing.assert_allclose(decay, 1.0 / (1.0 + 2.0 * edge_r / 0.1))
    assert forces.radius_of_effectiveness(0.1, 2.0, 100.0) == pytest.approx(99 * 0.1 / 2.0)
    assert forces.radius_of_effectiveness(0.1, 2.0, 0.5) == 0.5


def test_midpoint_subdivision_operator_reproduces_the_refined_mesh():
    x, topo = sphere_topo(100)
    faces, prolong = subdivide_midpoint(topo.faces, len(x))
    fine = prolong @ x
    assert len(faces) == 4 * len(topo.faces)
    assert fine.shape == (len(x) + len(unique_edges(topo.faces)[0]), 3)
    np.testing.assert_array_equal(fine[: len(x)], x)
    top = edge_topology(faces)
    assert top.valid_closed_manifold and top.genus == 0
    # Every new vertex is the midpoint of an original edge.
    edges = unique_edges(topo.faces)[0]
    np.testing.assert_allclose(fine[len(x):], 0.5 * (x[edges[:, 0]] + x[edges[:, 1]]))
    assert enclosed_volume(fine, faces) == pytest.approx(enclosed_volume(x, topo.faces))



def test_shrink_film_rest_lengths_keep_every_edge_pulling():
    """With ``film`` no edge is ever slack: short edges rest at the ratio of their own length."""
    lengths = np.array([0.2, 0.5, 1.0, 2.0])
    paper = forces.rest_lengths(lengths, 0.8, film=False)
    film = forces.rest_lengths(lengths, 0.8, film=True)
    assert np.allclose(paper, 0.8 * lengths.mean())
    assert (lengths[:2] < paper[:2]).all()                 # the paper's short springs go slack
    assert (film < lengths).all()                          # the film's never do
    assert np.allclose(film[:2], 0.8 * lengths[:2])
    assert np.allclose(film[2:], paper[2:])                # longer edges are unchanged


def test_tangential_smoothing_passes_reach_further_and_stay_in_the_tangent_plane():
    V, topo = sphere_topo(642)
    normals = vertex_normals(V, topo)
    free = np.ones(len(V), dtype=bool)
    free[5] = False                                           # in vertex 0's ring
    slide = np.cross(normals[0], [1.0, 0.0, 0.0])
    x = V.copy()
    x[0] += 0.05 * slide / np.linalg.norm(slide)              # a third of an edge along the sphere
    four = tangential_smoothing(x, normals, free, topo, 0.5, 4)
    # Every pass moves within the tangent planes of x, and never a fixed vertex.
    assert np.abs(np.einsum("ij,ij->i", four, normals)).max() < 1e-12
    assert not four[5].any()
    # Four passes are four single passes in the same tangent planes.
    y = x.copy()
    for _ in range(4):
        y += tangential_smoothing(y, normals, free, topo, 0.5)
    np.testing.assert_allclose(x + four, y, atol=1e-12)
    # The move is linear in the positions: what the slid vertex adds reaches one ring further
    # with each pass, and no further.
    rings = shortest_path(topo.adjacency, unweighted=True, indices=0)
    for passes in (1, 4):
        added = np.linalg.norm(tangential_smoothing(x, normals, free, topo, 0.5, passes)
                               - tangential_smoothing(V, normals, free, topo, 0.5, passes), axis=1)
        assert added[rings == passes].max() > 1e-6
        assert added[rings > passes].max() < 1e-15
