"""A coarse level floats off the points it spans, so the enclosure guard has less to put back;
over a cloud denser than itself it ends sooner."""

import numpy as np

from foil_addon.core import FoilParams, FoilSimulation, simulation
from foil_addon.core.constraints import contact
from foil_addon.core.guards.containment import Containment
from foil_testkit import clouds

DENSE = contact.FLOAT_POINTS_PER_VERTEX


def test_only_a_coarse_level_over_many_points_a_vertex_floats():
    assert contact.floats(20_000, 1_000, coarse=True)
    assert not contact.floats(20_000, 1_000, coarse=False)     # the finest level
    assert not contact.floats(2_000, 640, coarse=True)         # the 2k clouds' first level


def _first_level_put_backs(monkeypatch, threshold):
    """Vertices put back per iteration of the first level, and whether every point stayed in."""
    monkeypatch.setattr(contact, "FLOAT_POINTS_PER_VERTEX", threshold)
    guard, back = Containment.guard, [0]

    def counted(self, *args, **kwargs):
        reverted = guard(self, *args, **kwargs)
        back[0] += int(reverted.sum())
        return reverted

    monkeypatch.setattr(Containment, "guard", counted)
    sim = FoilSimulation(clouds.l_prism(2000), FoilParams(resolution=160, subdivisions=1))
    for info in sim.steps():
        if info.level > 0:
            break
    depth = sim.containment.depth
    return back[0] / sim.iteration, bool((depth > -10 * sim.containment.allowance).all())


def test_a_floating_coarse_level_needs_fewer_put_backs(monkeypatch):
    resting, enclosed_resting = _first_level_put_backs(monkeypatch, float("inf"))
    floating, enclosed_floating = _first_level_put_backs(monkeypatch, DENSE)
    assert enclosed_resting and enclosed_floating
    assert floating < 0.8 * resting, (floating, resting)


def test_after_a_floating_level_the_finest_settles_sooner():
    """The finest level starts on the shape a floating level landed on: its settle begins after
    SETTLE_AFTER_LANDING iterations; after a resting level, after SETTLE_AFTER."""
    from foil_addon.core.simulation import SETTLE_AFTER, SETTLE_AFTER_LANDING, SETTLE_DECAY
    assert SETTLE_AFTER_LANDING < SETTLE_AFTER
    for resolution, after in ((160, SETTLE_AFTER_LANDING), (1000, SETTLE_AFTER)):
        sim = FoilSimulation(clouds.l_prism(2000), FoilParams(resolution=resolution,
                                                             subdivisions=1))
        assert sim._floating_level == (after == SETTLE_AFTER_LANDING)
        for info in sim.steps():
            if info.level > 0:
                break
        assert sim.level_index == sim.plan.subdivisions and not sim._floating_level
        sim.iteration = sim.level_start + after
        assert sim._settling() == 1.0
        sim.iteration += 3
        assert sim._settling() == SETTLE_DECAY ** 3


def test_a_landed_level_measures_its_drift_over_the_shorter_window():
    """Floating, the drift test looks back CONVERGENCE_WINDOW iterations; once landed, only
    LANDING_WINDOW (at LANDING_EPSILON times the floating epsilon): the level rests on the shape
    it floated to, and the next level refines it."""
    from foil_addon.core.simulation import CONVERGENCE_WINDOW, LANDING_WINDOW
    assert LANDING_WINDOW < CONVERGENCE_WINDOW
    windows = {}
    for landed in (False, True):
        sim = FoilSimulation(clouds.l_prism(2000), FoilParams(resolution=160, subdivisions=1))
        assert sim._floating_level
        sim._landed = landed        # as if it had met its floating test at the start
        lengths = []
        for _ in range(CONVERGENCE_WINDOW + 5):
            if sim.step().level > 0:
                break
            lengths.append(len(sim._window))
        windows[landed] = max(lengths)
    assert windows == {False: CONVERGENCE_WINDOW + 1, True: LANDING_WINDOW + 1}


def _first_level_iterations(monkeypatch, points, coarse_epsilon):
    monkeypatch.setattr(simulation, "COARSE_EPSILON", coarse_epsilon)
    sim = FoilSimulation(points)
    for info in sim.steps():
        if info.level > 0 or info.done:
            break
    return sim.iteration


def test_only_a_coarse_level_over_a_cloud_denser_than_itself_ends_early(monkeypatch):
    """A coarse level with a point or more per vertex (the 2k clouds' first) ends at
    COARSE_EPSILON times its epsilon: the finest level refines its shape. One over a sparse
    cloud (the 12 points of the paper's box) settles fully: there the coarse shape is the
    membrane between the pins, which the finest level would take long to finish."""
    dense = clouds.l_prism(2000).points
    assert contact.level_is_dense(len(dense), FoilSimulation(dense).plan, 0)
    assert (_first_level_iterations(monkeypatch, dense, 4.0)
            < 0.85 * _first_level_iterations(monkeypatch, dense, 1.0))
    sparse = clouds.paper_box().points
    assert not contact.level_is_dense(len(sparse), FoilSimulation(sparse).plan, 0)
    assert (_first_level_iterations(monkeypatch, sparse, 4.0)
            == _first_level_iterations(monkeypatch, sparse, 1.0))


def _ends_with_snaps(snapped: int, landed: bool, subdivisions: int = 1) -> tuple[bool, int]:
    """Whether a still step with ``snapped`` new snaps ends the first level (floating unless it
    is the finest), and how many vertices it has."""
    sim = FoilSimulation(clouds.l_prism(8000),
                         FoilParams(resolution=1200, subdivisions=subdivisions))
    sim._landed = landed
    n = len(sim.state.x)
    sim._advance(0.0, 0.0, snapped, sim._begin())   # a step at full cap
    return sim.level_index > 0 or sim.done, n


def test_a_landed_level_is_not_held_by_a_trickle_of_snaps():
    """Its last vertices come onto the points one by one; the next level snaps anew. More snaps
    than LANDED_SNAPS a vertex, or any snap on a level that has not landed, still hold it."""
    ended, n = _ends_with_snaps(1, landed=True)
    assert ended and 1 <= simulation.LANDED_SNAPS * n < 2
    assert not _ends_with_snaps(2, landed=True)[0]
    assert not _ends_with_snaps(1, landed=False, subdivisions=0)[0]     # the finest level
    assert _ends_with_snaps(0, landed=False, subdivisions=0)[0]
