"""No network, no code run from data, no permission the add-on does not use (issue 5, Security)."""

import ast
import json
import re
import tomllib
from pathlib import Path

import pytest

from foil_addon import presets

ROOT = Path(__file__).resolve().parents[2]
# What the zip ships: the manifest leaves out foil_addon/core/batch/ (the command line's Dask
# batch, with its network and worker processes, is no part of the add-on).
_NOT_SHIPPED = [p.strip("/") for p in tomllib.loads((ROOT / "blender_manifest.toml").read_text())
                ["build"]["paths_exclude_pattern"] if p.startswith("/foil_addon/")]
ADDON_FILES = sorted(p for p in (ROOT / "foil_addon").rglob("*.py")
                     if not any(p.relative_to(ROOT).as_posix().startswith(e) for e in _NOT_SHIPPED)
                     ) + [ROOT / "__init__.py"]
FORBIDDEN_MODULES = {"socket", "urllib", "requests", "http", "subprocess", "ftplib", "pickle",
                     "marshal", "shelve"}
FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__"}


@pytest.mark.parametrize("path", ADDON_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_network_processes_or_code_from_data(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names = [node.module or ""]
        else:
            names = []
        for name in names:
            assert name.split(".")[0] not in FORBIDDEN_MODULES, f"{path.name} imports {name}"
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            assert node.func.id not in FORBIDDEN_CALLS, f"{path.name} calls {node.func.id}()"
        if isinstance(node, ast.Attribute):
            assert node.attr not in {"system", "popen"}, f"{path.name} uses .{node.attr}"


def test_presets_are_json_data(tmp_path):
    source = (ROOT / "foil_addon" / "presets.py").read_text()
    assert "json.load" in source and "import" not in source.split("json.load")[1][:200]
    data = json.loads((ROOT / "foil_addon" / "presets.json").read_text())
    assert presets.load_presets() == data


@pytest.mark.parametrize("preset, message", [
    ({"Bad": {"params": {"pressure": 1, "__import__('os')": 1}}}, "unknown Foil parameter"),
    ({"Bad": {"params": {"pressure": "__import__('os').system('x')"}}}, "pressure must be a number"),
    ({"Bad": {"params": {"max_iterations": -5}}}, "max_iterations"),
    ({"Bad": {"params": {"integrator": "rk4"}}}, "integrator"),
    ({"Bad": {"description": "no params"}}, "needs a 'params' object"),
    ({"Bad": ["not", "an", "object"]}, "needs a 'params' object"),
])
def test_presets_with_unknown_keys_or_values_are_rejected(tmp_path, preset, message):
    path = tmp_path / "presets.json"
    path.write_text(json.dumps(preset))
    with pytest.raises(ValueError, match=re.escape(message)):
        presets.load_presets(str(path))


def test_the_manifest_declares_only_the_files_permission_the_command_uses():
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    permissions = manifest.get("permissions", {})
    assert set(permissions) <= {"files"}, f"undeclared use or unused permission: {permissions}"
    writers = [p for p in ADDON_FILES if re.search(r"save_as_mainfile|write_mesh\(|open\([^)]*['\"]w",
                                                    p.read_text(encoding="utf-8"))]
    # files are written only by the command line (to the path the user gave), the core's IO and
    # the user's presets (into the extension's own user folder, Blender's place for it)
    assert {p.name for p in writers} <= {"cli.py", "pointio.py", "plyio.py", "ops_presets.py"}, \
        writers
    assert ("files" in permissions) == bool(writers)
    assert "network" not in permissions
