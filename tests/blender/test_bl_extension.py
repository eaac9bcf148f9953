"""The extension zip builds, validates, contains only the add-on, installs into a fresh Blender
(the bpy module with HOME in a scratch folder, in a subprocess) and wraps there."""

import os
import subprocess
import sys
import textwrap
import zipfile

import pytest

from blhelpers import REPO

BUILD = REPO / "scripts" / "build_extension.py"
EXIT_WHEELS_UNAVAILABLE = 3


@pytest.fixture(scope="module")
def extension_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run([sys.executable, str(BUILD), "--output-dir", str(out)],
                          capture_output=True, text=True, cwd=REPO, timeout=900)
    if proc.returncode == EXIT_WHEELS_UNAVAILABLE:
        pytest.skip(f"SciPy wheels could not be fetched (offline?): {proc.stderr.strip()[-300:]}")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    path = proc.stdout.strip().splitlines()[-1]
    assert path.endswith(".zip") and os.path.isfile(path), proc.stdout
    return path


def test_zip_holds_only_the_addon(extension_zip):
    names = zipfile.ZipFile(extension_zip).namelist()
    top = {n.split("/")[0] for n in names}
    assert top == {"blender_manifest.toml", "__init__.py", "foil_addon", "wheels"}, top
    assert "foil_addon/presets.json" in names and "foil_addon/core/simulation.py" in names
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    wheels = [n for n in names if n.startswith("wheels/")]
    assert len(wheels) == 8 and all("scipy-" in n for n in wheels)
    assert not [n for n in names if "numpy" in n], "NumPy comes from Blender"


INSTALL_SCRIPT = textwrap.dedent("""
    import os, sys
    import bpy
    zip_path = sys.argv[-1]
    # Blender puts the extensions' wheel folder on sys.path; this venv has its own SciPy earlier on
    # sys.path, which a real Blender does not. Put the wheel folder first, so the bundled wheel is
    # what the add-on imports, as in Blender.
    site = os.path.join(bpy.utils.user_resource("EXTENSIONS"), ".local", "lib",
                        "python{}.{}".format(*sys.version_info[:2]), "site-packages")
    os.makedirs(site, exist_ok=True)
    sys.path.insert(0, site)
    assert "scipy" not in sys.modules
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                             enable_on_install=True)
    module = "bl_ext.user_default.foil"
    assert module in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
    import numpy, scipy
    pkg = sys.modules[module]
    print("ADDON", pkg.__file__)
    print("SCIPY", scipy.__version__, scipy.__file__, "NUMPY", numpy.__version__)
    assert scipy.__file__.startswith(site), "SciPy from the bundled wheel"
    try:
        bpy.ops.wm.read_homefile(use_empty=True)
        corners = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
        dents = [(0.85, 0, 0), (-0.85, 0, 0), (0, 0.85, 0), (0, -0.85, 0)]
        mesh = bpy.data.meshes.new("Box")
        mesh.from_pydata(corners + dents, [], [])
        obj = bpy.data.objects.new("Box", mesh)
        bpy.context.scene.collection.objects.link(obj)
        bpy.context.view_layer.objects.active = obj
        s = bpy.context.scene.foil
        s.resolution_auto, s.resolution = False, 42
        s.subdivisions_auto, s.subdivisions = False, 0
        s.max_iterations = 150
        assert bpy.ops.foil.wrap() == {"FINISHED"}
        foil = bpy.data.objects["Box_foil"]
        print("FOIL", len(foil.data.vertices), len(foil.data.shape_keys.key_blocks))
        prefs = bpy.context.preferences.addons[module].preferences
        assert prefs.threads == 0 and abs(prefs.memory_ceiling_gib - 2.0) < 1e-6
        assert bpy.ops.foil.add_preset(name="Mine") == {"FINISHED"}
        user = bpy.utils.extension_path_user(module)
        assert os.path.isfile(os.path.join(user, "presets", "foil", "Mine.py")), user
        assert not os.path.exists(os.path.join(os.path.dirname(pkg.__file__), "presets"))
        print("PRESET", user)
        with open("cloud.xyz", "w") as fh:
            fh.write("\\n".join(" ".join(map(str, p)) for p in corners + dents))
        code = pkg.foil_addon.cli.main(["cloud.xyz", "-o", "cloud_foil.blend", "--resolution", "42",
                                        "--subdivisions", "0", "--max-iterations", "100"])
        assert code == 0 and os.path.isfile("cloud_foil.blend")
        print("CLI", code)
    finally:
        bpy.ops.preferences.addon_disable(module=module)  # the bpy module hangs on exit otherwise
    print("DONE")
""")


def test_installs_and_wraps_in_a_fresh_blender(extension_zip, tmp_path):
    script = tmp_path / "install_and_wrap.py"
    script.write_text(INSTALL_SCRIPT)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("BLENDER_", "PYTHONPATH"))}
    env["HOME"] = str(tmp_path / "home")
    proc = subprocess.run([sys.executable, str(script), extension_zip], capture_output=True,
                          text=True, cwd=tmp_path, env=env, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "DONE" in proc.stdout, out[-4000:]
    addon_line = next(line for line in proc.stdout.splitlines() if line.startswith("ADDON"))
    assert str(tmp_path / "home") in addon_line, "runs from the installed copy, not the source tree"
    assert "FOIL" in proc.stdout and "CLI 0" in proc.stdout
    assert "PRESET" in proc.stdout, "preferences and a user preset in the extension's user folder"
