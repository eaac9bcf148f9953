"""The batch's Blender route (``batch IN -o OUT --blend``, issue 41) without a Blender binary: a
stand-in executable runs this Python's bpy module as ``blender -b --command foil ...`` would
(the add-on registered from the tree, its command called with the arguments, unregistered)."""

from __future__ import annotations

import json
import os
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

from foil_addon.core.batch.cli import main  # noqa: E402
from foil_testkit import clouds  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PARAMS = ["--param", "target_vertices=100", "--param", "max_iterations=300"]

STAND_IN = """\
#!{python}
import os, sys
args = sys.argv[1:]
if args[:3] != ["-b", "--factory-startup", "--addons"] or args[4:6] != ["--command", "foil"]:
    sys.exit("stand-in: unexpected command line: " + " ".join(args))
sys.path.insert(0, {root!r})
import foil_addon
from foil_addon import cli
foil_addon.register()
code = cli.main(args[6:])
foil_addon.unregister()
sys.stdout.flush(), sys.stderr.flush()
os._exit(code)  # the bpy module can hang on a normal exit
"""

HANGING = """\
#!{python}
import subprocess, sys, time
child = subprocess.Popen(["sleep", "300"])
open({pid_file!r}, "w").write(str(child.pid))
time.sleep(300)
"""


def _executable(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    path.chmod(0o755)
    return path


def _report(out: Path) -> dict:
    return {row["input"]: row for row in json.loads((out / "report.json").read_text())["rows"]}


def test_blend_files_with_shape_keys_a_failure_with_its_reason_and_a_rerun_skips(tmp_path):
    bpy = pytest.importorskip("bpy")
    blender = _executable(tmp_path / "blender", STAND_IN.format(python=sys.executable,
                                                                root=str(ROOT)))
    src, out = tmp_path / "in", tmp_path / "out"
    src.mkdir()
    np.save(src / "a.npy", clouds.sphere(n=80, seed=1).points)
    np.savetxt(src / "b.xyz", clouds.sphere(n=80, seed=2).points)
    (src / "broken.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 9\n")
    command = [str(src), "-o", str(out), "--blend", "--blender", str(blender), "--workers", "2",
               "-q", *PARAMS]

    assert main(command) == 1
    rows = _report(out)
    assert {name: row["status"] for name, row in rows.items()} == \
        {"a.npy": "done", "b.xyz": "done", "broken.ply": "failed"}, rows
    assert "broken.ply" in rows["broken.ply"]["error"], rows["broken.ply"]
    assert not (out / "broken.blend").exists()
    blends = {name: out / Path(name).with_suffix(".blend") for name in ("a.npy", "b.xyz")}
    for name, path in blends.items():
        assert rows[name]["mesh"] == str(path) and rows[name]["vertices"] > 0
        assert rows[name]["valid"] == "n/a" and rows[name]["seconds"] > 0
    bpy.ops.wm.open_mainfile(filepath=str(blends["a.npy"]))
    foil = bpy.data.objects["a_foil"]
    assert len(foil.data.vertices) == rows["a.npy"]["vertices"]
    assert foil.data.shape_keys is not None and len(foil.data.shape_keys.key_blocks) > 1
    assert json.loads(foil["foil_params"])["target_vertices"] == 100
    bpy.ops.wm.read_homefile(use_empty=True)
    stamps = {name: path.stat().st_mtime_ns for name, path in blends.items()}

    assert main(command) == 1
    again = _report(out)
    assert {name for name, row in again.items() if row["status"] == "skipped"} == set(blends)
    assert {name: path.stat().st_mtime_ns for name, path in blends.items()} == stamps
    assert again["broken.ply"]["status"] == "failed"
    assert not [p for p in out.rglob(".*") if p.is_file()], "half-written files were left"


def test_past_the_timeout_blender_and_what_it_started_are_killed(tmp_path):
    pid_file = tmp_path / "child.pid"
    blender = _executable(tmp_path / "blender", HANGING.format(python=sys.executable,
                                                               pid_file=str(pid_file)))
    src, out = tmp_path / "in", tmp_path / "out"
    src.mkdir()
    np.save(src / "a.npy", clouds.sphere(n=80, seed=1).points)
    assert main([str(src), "-o", str(out), "--blend", "--blender", str(blender), "--workers",
                 "1", "--timeout", "2", "-q"]) == 1
    row = _report(out)["a.npy"]
    assert (row["status"], row["failure"]) == ("failed", "timeout") and "--timeout" in row["error"]
    child = int(pid_file.read_text())
    assert not psutil.pid_exists(child) or psutil.Process(child).status() == psutil.STATUS_ZOMBIE
    assert not list(out.rglob("*.blend")) and not [p for p in out.rglob(".*") if p.is_file()]


def test_no_blender_is_a_clear_message_and_exit_2(tmp_path, capsys, monkeypatch):
    src = tmp_path / "in"
    src.mkdir()
    np.save(src / "a.npy", clouds.sphere(n=80, seed=1).points)
    monkeypatch.delenv("BLENDER", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main([str(src), "-o", str(tmp_path / "out"), "--blend"]) == 2
    assert "--blend needs Blender" in capsys.readouterr().err
    assert main([str(src), "-o", str(tmp_path / "out"), "--blend", "--blender",
                 str(tmp_path / "nowhere" / "blender")]) == 2
    assert "nowhere" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
