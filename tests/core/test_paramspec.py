"""The panel's hard limits are derived from the bounds declared once on ``FoilParams`` fields:
a value the panel lets through (stored as float32, read back through ``clean_value``) is one the
core accepts, just beyond it the core refuses, and the metadata is complete and plain text."""

from dataclasses import fields

import numpy as np
import pytest

from foil_addon.core.params import FoilParams, meta, validate
from foil_addon.paramspec import BY_NAME, SPECS, clean_value

NUMERIC = [s for s in SPECS if s.kind in (int, float)]


def _as_blender_stores(spec, value):
    return clean_value(spec, np.float32(value) if spec.kind is float else int(value))


def _beyond(spec, bound, direction):
    step = 1 if spec.kind is int else abs(bound) * 0.5 + 1e-3
    return spec.kind(bound + direction * step)


@pytest.mark.parametrize("spec", NUMERIC, ids=lambda s: s.name)
def test_each_hard_limit_is_accepted_and_what_lies_beyond_is_refused(spec):
    for bound, direction in ((spec.hard_min, -1), (spec.hard_max, 1)):
        if bound is None:
            continue
        validate(FoilParams(**{spec.name: _as_blender_stores(spec, bound)}))
        with pytest.raises(ValueError, match=spec.name):
            validate(FoilParams(**{spec.name: _beyond(spec, bound, direction)}))


@pytest.mark.parametrize("spec", [s for s in NUMERIC if s.hard_max is None], ids=lambda s: s.name)
def test_a_field_without_a_panel_maximum_has_none_in_the_core(spec):
    validate(FoilParams(**{spec.name: spec.kind(10 ** 6)}))


def test_open_bounds_are_refused_by_the_core_and_kept_out_of_the_panel():
    for name in ("pressure", "margin", "smoothing", "min_angle"):
        info = meta(name)
        bound = info.min if info.min_open else info.max
        with pytest.raises(ValueError, match=name):
            FoilParams(**{name: float(bound)})
        spec = BY_NAME[name]
        assert (spec.hard_min > bound) if info.min_open else (spec.hard_max < bound)


def test_every_field_declares_its_metadata_once():
    for f in fields(FoilParams):
        info = meta(f.name)
        assert info.doc and "``" not in info.doc and "\n" not in info.doc, f.name
        assert info.group, f.name
        if BY_NAME[f.name].kind in (int, float):
            assert info.unit, f"FoilParams.{f.name} needs a unit"
