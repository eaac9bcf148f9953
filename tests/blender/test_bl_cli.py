"""The ``foil`` command (``blender -b --command foil ...``), called as Blender would call it."""

import bpy
import numpy as np
import pytest

from blhelpers import edge_face_counts, mesh_object, paper_box
from foil_addon import api, cli

FAST = ["--resolution", "42", "--subdivisions", "0", "--max-iterations", "150"]


def test_registered_as_a_command(addon):
    assert cli._handle is not None


def test_point_file_to_blend(empty_file, tmp_path, capsys):
    points = tmp_path / "box.xyz"
    np.savetxt(points, paper_box())
    out = tmp_path / "out" / "box_foil.blend"
    assert cli.main([str(points), "-o", str(out), "--stride", "2", *FAST]) == 0
    assert out.is_file()
    bpy.ops.wm.open_mainfile(filepath=str(out))
    src, foil = bpy.data.objects["box"], bpy.data.objects["box_foil"]
    assert len(src.data.vertices) == 12 and foil["foil_source"] == src
    assert (edge_face_counts(foil.data) == 2).all()
    assert foil.data.shape_keys is not None and len(foil.data.shape_keys.key_blocks) > 2
    assert "wrote" in capsys.readouterr().out


def test_blend_with_object(empty_file, tmp_path):
    mesh_object("Scan", paper_box(3.0))
    mesh_object("Other", paper_box())
    src_file = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src_file))
    out = tmp_path / "scene_foil.blend"
    assert cli.main([str(src_file), "--object", "Scan", "-o", str(out), "--no-animation",
                     "--pressure", "1.5", *FAST]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    foil = bpy.data.objects["Scan_foil"]
    assert foil.data.shape_keys is None
    assert '"pressure": 1.5' in foil["foil_params"]
    assert api.foils_of("Scan") == [foil] and not api.foils_of("Other")


@pytest.mark.parametrize("extra, expect", [([], (7, 90)), (["--fit-frame-range"], None)])
def test_a_blend_keeps_its_timeline_unless_asked(empty_file, tmp_path, extra, expect):
    mesh_object("Scan", paper_box())
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 7, 90
    src_file, out = tmp_path / "timeline.blend", tmp_path / "timeline_foil.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src_file))
    assert cli.main([str(src_file), "--object", "Scan", "-o", str(out), *extra, *FAST]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    if expect is None:
        assert scene.frame_start == 7 and scene.frame_end != 90
    else:
        assert (scene.frame_start, scene.frame_end) == expect


@pytest.mark.parametrize("argv, message", [
    (["missing.ply", "-o", "x.blend"], "input file not found"),
    (["{blend}", "--object", "Nope", "-o", "x.blend"], "has no object named 'Nope'"),
    (["{txt}", "-o", "x.blend", "--margin", "-1"], "margin"),
])
def test_errors_exit_1_with_a_message(empty_file, tmp_path, capsys, argv, message):
    blend = tmp_path / "s.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    txt = tmp_path / "p.txt"
    np.savetxt(txt, paper_box())
    argv = [a.format(blend=blend, txt=txt) for a in argv]
    assert cli.main(argv) == 1
    assert message in capsys.readouterr().err


def test_bad_command_line_exits_2(capsys):
    assert cli.main(["--pressure", "high"]) == 2
    assert cli.main(["--help"]) == 0
    assert "--snapping-tolerance" in capsys.readouterr().out
