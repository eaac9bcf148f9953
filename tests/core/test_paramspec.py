"""The panel's hard limits (``paramspec.UI``) mirror ``FoilParams`` validation: a value the panel
lets through is one the core accepts, and a limit the core has the panel knows too."""

import pytest

from foil_addon.core.params import FoilParams, validate
from foil_addon.paramspec import SPECS

NUMERIC = [s for s in SPECS if s.kind in (int, float)]


def _beyond(spec, bound, direction):
    step = 1 if spec.kind is int else abs(bound) * 0.5 + 1e-3
    return spec.kind(bound + direction * step)


@pytest.mark.parametrize("spec", NUMERIC, ids=lambda s: s.name)
def test_each_hard_limit_is_accepted_and_what_lies_beyond_is_refused(spec):
    for bound, direction in ((spec.hard_min, -1), (spec.hard_max, 1)):
        if bound is None:
            continue
        validate(FoilParams(**{spec.name: spec.kind(bound)}))
        with pytest.raises(ValueError, match=spec.name):
            validate(FoilParams(**{spec.name: _beyond(spec, bound, direction)}))


@pytest.mark.parametrize("spec", [s for s in NUMERIC if s.hard_max is None], ids=lambda s: s.name)
def test_a_field_without_a_panel_maximum_has_none_in_the_core(spec):
    validate(FoilParams(**{spec.name: spec.kind(10 ** 6)}))
