"""Every bad input is reported with a clear message; the scene is left as it was."""

import bpy
import numpy as np
import pytest

from blhelpers import mesh_object, paper_box, set_params
from foil_addon import api
from foil_addon.source import SourceError, points_from_object


def wrap_error(**kwargs) -> str:
    before = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.foil.wrap(**kwargs)
    assert sorted(o.name for o in bpy.data.objects) == before, "nothing added on error"
    assert not bpy.context.window_manager.foil_status.running
    return str(err.value)


def test_no_object(empty_file):
    assert "No object to wrap" in wrap_error()


def test_unknown_name(empty_file):
    assert "no object named 'Nope'" in wrap_error(source="Nope")


def test_non_mesh_object(empty_file):
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.view_layer.objects.active = cam
    assert "'Cam' is a camera object; Foil wraps mesh and point cloud objects" in wrap_error()


def test_empty_mesh(empty_file):
    mesh_object("Empty", np.zeros((0, 3)))
    assert "'Empty' has no vertices" in wrap_error()


def test_too_few_points(empty_file):
    mesh_object("Three", np.eye(3))
    assert "only 3 point(s); Foil needs at least 4" in wrap_error()


def test_nan_coordinates(empty_file):
    pts = paper_box()
    pts[3, 1] = np.nan
    mesh_object("Bad", pts)
    msg = wrap_error()
    assert "'Bad' has 1 of 12 points with NaN or infinite coordinates" in msg and "index 3" in msg


def test_degenerate_cloud_reported_from_core(empty_file):
    mesh_object("Dupes", np.ones((10, 3)))  # 10 points, 1 distinct: the core's ValueError
    assert "distinct" in wrap_error()


def test_invalid_parameter_reported(empty_file):
    mesh_object("Box", paper_box())
    set_params(bpy.context.scene, smoothing_interval=1)
    bpy.context.scene.foil["max_frames"] = 1  # below the UI's min: as a script could set it
    assert "max_frames" in wrap_error()


def test_source_error_api(empty_file):
    with pytest.raises(SourceError, match="No object"):
        points_from_object(None)
    assert issubclass(SourceError, ValueError)
    assert isinstance(api.SourceError("x"), ValueError)


def test_poll_refuses_what_cannot_be_wrapped(empty_file, monkeypatch):
    """In the UI (strict poll) a camera, or nothing, cannot be wrapped, and the tooltip says why;
    a mesh can. Headless scripts may name the source, which poll cannot see."""
    from foil_addon import ops_wrap
    monkeypatch.setattr(ops_wrap, "interactive", lambda: True)
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.view_layer.objects.active = cam
    assert not bpy.ops.foil.wrap.poll()
    with pytest.raises(RuntimeError, match="'Cam' is a camera object"):
        bpy.ops.foil.wrap()
    bpy.context.view_layer.objects.active = None
    assert not bpy.ops.foil.wrap.poll()
    mesh_object("Box", paper_box())
    assert bpy.ops.foil.wrap.poll()
