"""The main job end to end on its smallest scene: ``demo_scenes/paper_box.py`` in its own process
(as ``bash scripts/demo.sh`` runs it), at a tiny render size, then the saved .blend reloaded in a
fresh process. Without the ``bpy`` module the end-to-end test is skipped."""

from __future__ import annotations

import csv
import importlib.util
import json
import struct
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HAS_BPY = importlib.util.find_spec("bpy") is not None
WIDTH, HEIGHT = 96, 72

RELOAD = r"""
import json, sys
import bpy
from bpy_extras import anim_utils
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
foil = next(o for o in bpy.data.objects if "foil_source" in o)
key = foil.data.shape_keys
anim = key.animation_data
fcurves = anim_utils.action_get_channelbag_for_slot(anim.action, anim.action_slot).fcurves
print("FOILTEST " + json.dumps({
    "foil": foil.name, "source": foil["foil_source"].name, "vertices": len(foil.data.vertices),
    "keys": [b.name for b in key.key_blocks], "relative": key.use_relative,
    "animated": [f.data_path for f in fcurves],
    "frames": [bpy.context.scene.frame_start, bpy.context.scene.frame_end],
    "objects": sorted(o.name for o in bpy.data.objects),
}))
"""


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()[:24]
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    return struct.unpack(">II", data[16:24])


@pytest.mark.skipif(not HAS_BPY, reason="needs the bpy module (pip install 'bpy==4.5.*')")
def test_paper_box_scene_end_to_end(tmp_path):
    out = tmp_path / "paper_box"
    run = subprocess.run(
        [sys.executable, str(REPO / "demo_scenes" / "paper_box.py"), "--out", str(out),
         "--resolution", f"{WIDTH}x{HEIGHT}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=240)
    log = f"stdout:\n{run.stdout[-4000:]}\nstderr:\n{run.stderr[-4000:]}"
    assert run.returncode == 0, log
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] and all(summary["checks"].values()), summary["checks"]
    assert "paper_box: 12 points ->" in run.stdout and "-- OK" in run.stdout, log
    assert "[########################] 100%" in run.stderr, "the progress bar reaches 100%"

    renders = ["iteration_0000.png", "final.png", "final_closeup.png"]
    renders += [f"iteration_{i:04d}.png" for i in (10, 20, 40, 55) if i < summary["iterations"]]
    for name in renders:
        assert png_size(out / name) == (WIDTH, HEIGHT), name
    for name in ("contact_sheet.png", "max_displacement.png", "mean_nn_distance.png"):
        assert png_size(out / name)[0] > 100, name
    from PIL import Image
    with Image.open(out / "contraction.gif") as gif:
        assert gif.size == (WIDTH, HEIGHT) and gif.n_frames == len(renders) - 1, "one per render"

    with open(out / "diagnostics.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert {"iteration", "max_displacement", "mean_nn_distance"} <= set(rows[0])
    iterations = [int(r["iteration"]) for r in rows]
    assert iterations[0] == 0 and iterations[-1] == summary["iterations"]
    assert set(range(summary["iterations"] + 1)) <= set(iterations), "one row per iteration"

    blend = out / "paper_box.blend"
    reload = subprocess.run([sys.executable, "-c", RELOAD, str(blend)], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120)
    line = next((ln for ln in reload.stdout.splitlines() if ln.startswith("FOILTEST ")), None)
    assert reload.returncode == 0 and line, reload.stdout[-2000:] + reload.stderr[-2000:]
    info = json.loads(line[len("FOILTEST "):])
    assert info["source"] == "PaperBox" and info["foil"] == "PaperBox_foil"
    assert info["vertices"] == summary["foil_vertices"]
    assert info["relative"] is False and "eval_time" in info["animated"]
    keys = info["keys"]
    assert keys[0] == "Basis" and keys[1] == "iteration_00000"
    assert len(keys) == summary["shape_keys"] >= 3
    for i in (10, 20, 40, 55):
        if i < summary["iterations"]:
            assert f"iteration_{i:05d}" in keys
    assert keys[-1] == f"iteration_{summary['iterations']:05d}"
    assert info["frames"][1] > info["frames"][0]
    assert {"PaperBox", "PaperBox_points", "PaperBox_foil", "Camera"} <= set(info["objects"])


def test_run_all_table_reports_failures_and_errors():
    spec = importlib.util.spec_from_file_location("foil_demo_run_all", REPO / "demo_scenes" / "run_all.py")
    run_all = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_all)
    good = dict(scene="a", points=12, foil_vertices=2554, iterations=98, wrap_seconds=1.2,
                enclosed_fraction=1.0, closed_manifold=True, self_intersections=0, min_angle=30.4,
                converged=True, ok=True, checks={"converged": True})
    bad = dict(good, scene="b", enclosed_fraction=0.739, ok=False,
               checks={"converged": True, "every point enclosed": False})
    text = run_all.table([(good, 10.0), (bad, 12.0), ({"scene": "c", "error": "exit status 2"}, 1.0)])
    lines = text.splitlines()
    assert lines[0] == run_all.HEADER and len(lines) == 5
    assert lines[2].endswith("| OK |") and "100.0%" in lines[2]
    assert "73.9%" in lines[3] and "FAILED: every point enclosed" in lines[3]
    assert "error: exit status 2" in lines[4]
