"""User presets with Blender's preset system, stored in the extension's user folder: saved with
+, listed in the menu beside the shipped ones, applied, removed with -."""

import os
from pathlib import Path

import bpy
import pytest

import foil_addon
from foil_addon import ops_presets, props
from foil_addon.core import FoilParams


@pytest.fixture
def user_folder(empty_file, tmp_path, monkeypatch):
    monkeypatch.setattr(ops_presets, "user_root", lambda create=False: str(tmp_path))
    # AddPresetBase makes Blender's user scripts/presets folder before it calls add(): keep
    # that in tmp_path too, not in the real user configuration
    scripts = tmp_path / "scripts"
    monkeypatch.setattr(bpy.utils, "user_resource",
                        lambda kind, path="", create=False: str(scripts / path))
    ops_presets.register_preset_path()
    yield tmp_path / "presets" / "foil"
    ops_presets.unregister_preset_path()


def test_a_user_preset_is_saved_applied_and_removed(user_folder):
    addon_dir = Path(foil_addon.__file__).parent
    before = sorted(addon_dir.rglob("*"))
    settings = bpy.context.scene.foil
    props.settings_from_values(settings, {"pressure": 2.5, "epsilon": 1e-3})
    settings.detail_size_auto, settings.animation_length = False, 120
    assert bpy.ops.foil.add_preset(name="My Scan") == {"FINISHED"}
    saved = user_folder / "My_Scan.py"
    assert saved.is_file(), os.listdir(user_folder.parent.parent)
    assert sorted(addon_dir.rglob("*")) == before, "nothing is written into the add-on folder"

    bpy.ops.foil.apply_preset(preset="Default")
    settings.detail_size_auto, settings.animation_length = True, 250
    assert props.params_from_settings(settings) == FoilParams()
    assert bpy.utils.preset_find("My_Scan", "foil") == str(saved)
    bpy.ops.script.execute_preset(filepath=str(saved), menu_idname="FOIL_MT_presets")
    assert props.params_from_settings(settings) == FoilParams(pressure=2.5, epsilon=1e-3)
    assert not settings.detail_size_auto and settings.animation_length == 120

    assert bpy.ops.foil.add_preset(name="My_Scan", remove_name=True) == {"FINISHED"}
    assert not saved.exists()


def test_the_preset_menu_lists_shipped_and_user_presets(user_folder):
    from foil_addon import presets
    assert bpy.ops.foil.add_preset(name="Mine") == {"FINISHED"}
    shipped = [name for name in presets.PRESETS]
    assert "Default" in shipped
    files = [f for path in bpy.utils.preset_paths("foil") for f in os.listdir(path)]
    assert "Mine.py" in files
