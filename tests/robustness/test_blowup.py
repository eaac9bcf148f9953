"""The blow-up guard: parameters that break the CFL bound or let the dynamics diverge are caught,
the run stops, the message names the parameter to change, and the result is the last valid state.
"""

import numpy as np
import pytest

from foil_addon.core import FoilParams, FoilSimulation, wrap
from robust_strategies import assert_valid_foil

CLOUD = np.random.default_rng(1).normal(size=(300, 3))
SMALL = dict(resolution=42, subdivisions=0, max_iterations=120)


def assert_stopped_naming(result, *names) -> None:
    assert not result.converged
    assert any(name in result.message for name in names), result.message
    assert_valid_foil(result, CLOUD)


@pytest.mark.parametrize("integrator", ["euler", "semi-implicit"])
@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
def test_a_time_step_that_overflows_stops_with_the_last_valid_state(integrator):
    result = wrap(CLOUD, FoilParams(**SMALL, integrator=integrator, time_step=1e300))
    assert "diverged" in result.message
    assert_stopped_naming(result, "time_step")
    assert result.iterations < SMALL["max_iterations"], "stopped at once, not at the cap"


def test_divergence_mid_run_rolls_back_to_the_last_checkpoint():
    sim = FoilSimulation(CLOUD, FoilParams(**SMALL, epsilon=1e-12))  # still running after 15
    for _ in range(15):
        sim.step()
    checkpoint_iteration, checkpoint_x = sim._checkpoint.iteration, sim._checkpoint.x
    assert not sim.done and not np.array_equal(sim.x, checkpoint_x), "moved on since the checkpoint"
    sim.v[:] = np.inf                      # what an overflowing force would leave behind
    info = sim.step()
    assert sim.done and np.isnan(info.max_displacement)
    assert np.array_equal(sim.x, checkpoint_x), "the state kept is the last validated one"
    result = sim.result()
    assert result.stats["iteration"].max() <= max(checkpoint_iteration, sim.iteration)
    assert "lower time_step or pressure, or raise damping" in result.message
    assert_valid_foil(result, CLOUD)


@pytest.mark.parametrize("field, value", [("damping", 0.0), ("time_step", 0.0), ("pressure", 0.0),
                                          ("pressure", float("inf")), ("time_step", float("nan"))])
def test_impossible_physics_is_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"FoilParams.{field}"):
        FoilParams(**{field: value})


def test_explicit_euler_far_above_the_cfl_bound_names_time_step():
    """Level.build compares a user time_step with 2/omega_max (the step cap would hide the blow-up)."""
    result = wrap(CLOUD, FoilParams(**SMALL, integrator="euler", time_step=10.0))
    assert_stopped_naming(result, "time_step")


def test_explicit_euler_without_damping_names_damping():
    """Above the bound and undamped: the refusal names both knobs."""
    result = wrap(CLOUD, FoilParams(**SMALL, integrator="euler", damping=1e-9, time_step=5.0))
    assert_stopped_naming(result, "damping")


def test_huge_pressure_still_gives_a_valid_enclosing_foil():
    """The step cap (a quarter edge per iteration) bounds how fast any pressure can move the foil,
    and the contacts and guards hold it on the points: a millionfold pressure either settles or
    stops saying to lower it, and in both cases the foil is valid and encloses the cloud."""
    from robust_strategies import unenclosed
    result = wrap(CLOUD, FoilParams(**SMALL, pressure=1e6))
    assert result.converged or "pressure" in result.message, result.message
    assert_valid_foil(result, CLOUD)
    assert len(unenclosed(result, CLOUD)) == 0


@pytest.mark.parametrize("integrator", ["euler", "semi-implicit"])
def test_a_time_step_inside_the_bound_is_accepted(integrator):
    cfl = FoilSimulation(CLOUD, FoilParams(**SMALL, integrator=integrator)).level.cfl
    sim = FoilSimulation(CLOUD, FoilParams(**SMALL, integrator=integrator, time_step=0.5 * cfl))
    assert not sim.done and sim.level.dt == 0.5 * cfl
    info = sim.step()
    assert info.iteration == 1 and np.isfinite(info.max_displacement)
