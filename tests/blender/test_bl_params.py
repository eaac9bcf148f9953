"""Blender properties, presets and command-line options are generated from FoilParams."""

from dataclasses import fields

import bpy
import pytest

from foil_addon import cli, paramspec, presets, props
from foil_addon.core import FoilParams


def test_every_field_has_a_property_and_ui_metadata(empty_file):
    settings = bpy.context.scene.foil
    for f in fields(FoilParams):
        assert hasattr(settings, f.name), f.name
        spec = paramspec.BY_NAME[f.name]
        assert spec.doc, f"FoilParams.{f.name} has no docstring for its tooltip"
        if spec.nullable:
            assert hasattr(settings, spec.auto_name)


def test_tooltips_carry_units(empty_file):
    rna = bpy.context.scene.foil.bl_rna.properties
    assert "[scene units]" in rna["snapping_tolerance"].description
    assert "[degrees]" in rna["min_angle"].description
    assert "Auto" in rna["epsilon"].description  # "None: ..." reads "Auto: ..."
    assert rna["snapping_tolerance"].subtype == "DISTANCE"


def test_default_settings_give_default_params(empty_file):
    assert props.params_from_settings(bpy.context.scene.foil) == FoilParams()


def test_settings_round_trip(empty_file):
    settings = bpy.context.scene.foil
    values = dict(pressure=2.5, resolution=500, epsilon=1e-3, integrator="euler",
                  self_collision=False, margin=0.3)
    props.settings_from_values(settings, values)
    assert props.params_from_settings(settings) == FoilParams(**values)
    props.settings_from_values(settings, dict(resolution=None))
    assert props.params_from_settings(settings).resolution is None
    assert settings.resolution == 500  # the manual value is kept behind "Auto"


def test_groups_follow_the_paper():
    titles = [t for t, _r, _s in paramspec.groups()]
    assert titles[:6] == ["Foil", "Physics", "Constraints", "Smoothing and Refinement",
                          "Convergence", "Recording"]


def test_presets_are_valid_data():
    assert "Default" in presets.PRESETS
    assert presets.preset_params("Default") == FoilParams()
    for name in presets.PRESETS:
        assert isinstance(presets.preset_params(name), FoilParams)
    with pytest.raises(KeyError, match="unknown preset"):
        presets.preset_values("nope")


def test_apply_preset_operator(empty_file):
    settings = bpy.context.scene.foil
    settings.pressure = 7.0
    bpy.ops.foil.apply_preset(preset="Paper (explicit Euler)")
    p = props.params_from_settings(settings)
    assert p.integrator == "euler" and p.pressure == FoilParams().pressure


def test_cli_options_come_from_fields():
    parser = cli.build_parser()
    flags = {a for action in parser._actions for a in action.option_strings}
    for spec in paramspec.SPECS:
        assert spec.cli_flag in flags
    args = parser.parse_args(["in.ply", "-o", "out.blend", "--pressure", "2", "--epsilon", "auto",
                              "--no-self-collision", "--resolution", "300"])
    p = cli.params_from_args(args)
    assert p == FoilParams(pressure=2.0, epsilon=None, self_collision=False, resolution=300)
    args = parser.parse_args(["in.ply", "-o", "o.blend", "--preset", "Quick preview", "--mass", "3"])
    assert cli.params_from_args(args) == presets.preset_params("Quick preview").replace(mass=3.0)


def _texts():
    """(where, label, description) of every operator, panel and property the add-on registers."""
    import foil_addon
    out = []
    for cls in foil_addon.classes():
        if issubclass(cls, bpy.types.Operator):
            module, name = cls.bl_idname.split(".")
            rna = getattr(getattr(bpy.ops, module), name).get_rna_type()
        elif issubclass(cls, bpy.types.PropertyGroup):
            rna = cls.bl_rna
        else:
            out.append((cls.__name__, getattr(cls, "bl_label", ""), ""))
            continue
        out.append((cls.__name__, rna.name, rna.description))
        out += [(cls.__name__, p.name, p.description) for p in rna.properties
                if p.identifier != "rna_type" and not p.is_hidden]
    return out


def test_labels_are_title_case_and_tooltips_plain_text(empty_file):
    """Blender's style: Title Case labels, one-line plain-text descriptions (no reST markup)."""
    small = {"a", "an", "and", "as", "at", "by", "for", "from", "in", "of", "on", "or", "per",
             "the", "to"}
    texts = _texts()
    assert len(texts) > 40
    for where, label, description in texts:
        assert "``" not in description and "\n" not in description and "  " not in description, \
            (where, label, description)
        words = label.split()
        assert all(w in small or not w[0].isalpha() or w[0].isupper() for w in words[1:]) \
            and (not words or not words[0][0].isalpha() or words[0][0].isupper()), (where, label)
