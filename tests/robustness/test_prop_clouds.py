"""Random hostile clouds: every wrap returns a valid foil or refuses with a clear ValueError.

Each case is a cloud of robust_strategies.clouds (duplicates, clusters, 1000x outliers, coplanar
and collinear sets, 1e-6..1e6 magnitudes, float32/float64), wrapped with a small foil or with
random parameters. Never a NaN, a crash, an invalid mesh or a silent bad mesh.
"""

from hypothesis import Phase, event, given, note, settings
from hypothesis import strategies as st

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry import quality
from robust_strategies import (assert_clear_refusal, assert_valid_foil, clouds, params,
                               small_params, unenclosed)


def wrap_or_refuse(points, p: FoilParams):
    """The result, or None after checking that the refusal is a clear ValueError."""
    try:
        result = wrap(points, p)
    except ValueError as exc:
        assert_clear_refusal(exc)
        event(f"refused: {str(exc).split(';')[0][-40:]}")
        return None
    event("wrapped, converged" if result.converged else "wrapped, not converged")
    return result


@given(clouds())
def test_hostile_cloud_gives_a_valid_foil_or_a_clear_refusal(case):
    points, spec = case
    note(f"cloud {spec}")
    result = wrap_or_refuse(points, small_params())
    if result is not None:
        assert_valid_foil(result, points)


@given(clouds(max_points=200), st.data())
def test_random_parameters_give_a_valid_foil_or_a_clear_refusal(case, data):
    points, spec = case
    diagonal = max(quality.bbox_diagonal(points), 1e-300)
    p = data.draw(params(diagonal), label="params")
    note(f"cloud {spec}")
    result = wrap_or_refuse(points, p)
    if result is not None:
        assert_valid_foil(result, points)


@settings(phases=[Phase.explicit, Phase.generate])  # the first miss is enough: no shrinking
@given(clouds())
def test_every_point_of_a_hostile_cloud_is_enclosed(case):
    points, spec = case
    note(f"cloud {spec}")
    result = wrap_or_refuse(points, small_params())
    if result is not None:
        missed = unenclosed(result, points)
        assert len(missed) == 0, f"{len(missed)} of {len(points)} points outside the foil"
