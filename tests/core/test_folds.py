"""The per-step fold guard: a step may not close two neighbouring triangles like a book past
FOLD_COS, nor turn a triangle over; everything else moves as proposed."""

import numpy as np
import pytest

from foil_addon.core.guards import folds

# Two triangles hinged on the edge a-b, and a third one apart from them that only ever slides.
FACES = np.array([[0, 1, 2], [1, 0, 3], [4, 5, 6]])
HINGE = np.array([[0, 1]])          # the faces on each interior edge (the only one: a-b)


def book(angle_deg):
    """The hinge with its second leaf lifted by ``angle_deg`` (0: flat; the normals of the two
    leaves then meet at that angle, so the crease's cosine is cos(angle))."""
    t = np.radians(angle_deg)
    return np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -np.cos(t), np.sin(t)],
                     [5, 0, 0], [6, 0, 0], [5, 1, 0]], float)


def guard(old, new):
    """The guard on the step old -> new (a leaf turning by more than 90 degrees in one step counts
    as turned over, so the steps here stay well below that)."""
    x = new.copy()
    reverted = folds.fold_guard(old, x, FACES, HINGE)
    return x, reverted


def slide(x):
    """The lone triangle moved along its own plane: nothing to refuse there."""
    x = x.copy()
    x[4:] += [0.1, 0.2, 0.0]
    return x


FOLD_DEG = float(np.degrees(np.arccos(folds.FOLD_COS)))


def test_the_crease_of_the_test_book_has_the_cosine_it_is_built_with():
    x = book(FOLD_DEG)
    n, _ = folds.face_normals_areas(x, FACES)
    assert np.dot(n[0], n[1]) == pytest.approx(folds.FOLD_COS)


def test_a_step_that_bends_less_than_the_limit_moves_as_proposed():
    old, new = book(FOLD_DEG - 40), slide(book(FOLD_DEG - 10))
    x, reverted = guard(old, new)
    np.testing.assert_array_equal(x, new)
    assert not reverted.any()


def test_a_step_that_folds_past_the_limit_puts_the_hinge_back_and_only_the_hinge():
    old, new = book(FOLD_DEG - 40), slide(book(FOLD_DEG + 10))
    x, reverted = guard(old, new)
    np.testing.assert_array_equal(x[:4], old[:4])
    np.testing.assert_array_equal(x[4:], new[4:])
    assert reverted.tolist() == [True] * 4 + [False] * 3


def test_a_crease_already_past_the_limit_may_open_but_not_close_further():
    old = book(FOLD_DEG + 10)
    x, reverted = guard(old, book(FOLD_DEG + 5))
    assert not reverted.any()
    x, reverted = guard(old, book(FOLD_DEG + 15))
    np.testing.assert_array_equal(x, old)
    assert reverted[:4].all()


def test_a_step_that_turns_a_triangle_over_is_put_back():
    old = book(0.0)
    new = old.copy()
    new[6] = [5.5, -1.0, 0.0]             # the lone triangle's apex crosses its base: turned
    x, reverted = guard(old, new)
    np.testing.assert_array_equal(x, old)
    assert reverted.tolist() == [False] * 4 + [True] * 3


def test_checks_of_the_moved_faces_put_back_what_whole_checks_do():
    """A step's guard asked again after vertices moved (here also past their step, so that later
    checks find folds too) looks only at the faces around what moved; each answer is a whole
    check's, to the last bit."""
    from foil_addon.core.geometry.mesh import Topology, edge_face_pairs, face_edge_index
    from foil_addon.core.model.sphere import initial_foil
    x_old, faces = initial_foil(400, np.zeros(3), 1.0)
    topo = Topology.from_faces(faces, len(x_old))
    edge_faces = edge_face_pairs(face_edge_index(topo), len(topo.edges))
    rng = np.random.default_rng(8)
    x = x_old + rng.normal(scale=0.06, size=x_old.shape)     # about half an edge
    step, whole = x.copy(), x.copy()
    guard = folds.FoldGuard(x_old, faces, edge_faces)
    later = 0
    for check in range(5):
        got, expected = guard.guard(step), folds.fold_guard(x_old, whole, faces, edge_faces)
        np.testing.assert_array_equal(step, whole)
        np.testing.assert_array_equal(got, expected)
        later += int(got.sum()) if check else 0
        moved = np.flatnonzero(rng.random(len(x)) < 0.3)
        share = rng.choice([0.5, 2.0], len(moved))[:, None]
        for y in (step, whole):
            y[moved] = x_old[moved] + share * (y[moved] - x_old[moved])
    assert later > 0
