"""Point and mesh files: every format, every variant, and every way a file can be broken."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foil_addon.core.fileio.pointio import read_mesh, read_points, write_mesh
from foil_testkit.testshapes import icosphere

RNG = np.random.default_rng(0)
PTS = RNG.normal(size=(50, 3))


def ply_header(fmt, n, vertex_props, faces=None, before=""):
    head = f"ply\nformat {fmt} 1.0\ncomment test\n{before}element vertex {n}\n"
    head += "".join(f"property {t} {name}\n" for name, t in vertex_props)
    if faces is not None:
        head += f"element face {faces}\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
    return (head + "end_header\n").encode()


PROPS = [("nx", "float"), ("x", "double"), ("red", "uchar"), ("y", "float"), ("z", "short"),
         ("quality", "int")]
NP = {"float": "f4", "double": "f8", "uchar": "u1", "short": "i2", "int": "i4"}


def mixed_vertices(endian):
    dt = np.dtype([(name, endian + NP[t]) for name, t in PROPS])
    rec = np.zeros(len(PTS), dt)
    rec["x"], rec["y"], rec["z"] = PTS[:, 0], PTS[:, 1], np.round(PTS[:, 2] * 100)
    rec["nx"], rec["red"], rec["quality"] = 7.0, 200, -5
    expect = np.stack([rec["x"], rec["y"], rec["z"]], 1).astype(np.float64)
    return rec, expect


@pytest.mark.parametrize("fmt,endian", [("binary_little_endian", "<"), ("binary_big_endian", ">")])
def test_binary_ply_with_mixed_types_and_extra_elements(tmp_path, fmt, endian):
    rec, expect = mixed_vertices(endian)
    camera = np.array([(1.0, 2)], dtype=[("a", endian + "f4"), ("b", endian + "i4")])
    faces = np.zeros(2, dtype=[("flags", "u1"), ("n", "u1"), ("i", endian + "i4", (3,))])
    faces["n"], faces["i"] = 3, [[0, 1, 2], [2, 3, 4]]
    before = "element camera 1\nproperty float a\nproperty int b\n"
    path = tmp_path / "cloud.ply"
    path.write_bytes(ply_header(fmt, len(PTS), PROPS, 2, before) + camera.tobytes()
                     + rec.tobytes() + faces.tobytes())
    assert np.array_equal(read_points(path), expect)
    V, F = read_mesh(path)
    assert np.array_equal(V, expect) and F.tolist() == [[0, 1, 2], [2, 3, 4]]


def test_ascii_ply_and_polygon_faces(tmp_path):
    body = "".join(f"{x!r} {y!r} {z!r} 255 0.5\n" for x, y, z in PTS[:5])
    body += "0 4 0 1 2 3\n1 3 1 2 4\n"
    path = tmp_path / "a.ply"
    head = ply_header("ascii", 5, [("x", "double"), ("y", "double"), ("z", "double"),
                                   ("alpha", "uchar"), ("s", "float")], 2)
    path.write_bytes(head + body.encode())
    assert np.array_equal(read_points(path), PTS[:5])
    assert read_mesh(path)[1].tolist() == [[0, 1, 2], [0, 2, 3], [1, 2, 4]]


def test_binary_ply_with_mixed_polygon_sizes(tmp_path):
    sizes = [3, 4, 4, 5, 3, 3]
    body = b""
    for k in sizes:
        body += np.array([k], "u1").tobytes() + np.arange(k, dtype="<i4").tobytes()
    head = (b"ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\n"
            b"property float y\nproperty float z\nelement face 6\n"
            b"property list uchar int vertex_indices\nend_header\n")
    path = tmp_path / "poly.ply"
    path.write_bytes(head + np.zeros((5, 3), "<f4").tobytes() + body)
    F = read_mesh(path)[1]
    assert len(F) == sum(k - 2 for k in sizes)
    assert F[:3].tolist() == [[0, 1, 2], [0, 1, 2], [0, 2, 3]]


def test_write_read_round_trip(tmp_path):
    V, F = icosphere(2)
    for name in ("m.ply", "m.obj"):
        write_mesh(tmp_path / name, V, F)
        V2, F2 = read_mesh(tmp_path / name)
        assert np.array_equal(V2, V) and np.array_equal(F2, F)
        assert np.array_equal(read_points(tmp_path / name), V)


@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 40), st.just(3)),
              elements=st.floats(-1e6, 1e6, allow_nan=False, width=64)))
def test_ply_and_xyz_round_trip_any_coordinates(tmp_path_factory, P):
    d = tmp_path_factory.mktemp("rt")
    write_mesh(d / "p.ply", P, np.zeros((0, 3), int))
    assert np.array_equal(read_points(d / "p.ply"), P)
    np.savetxt(d / "p.xyz", P, fmt="%.17g")
    assert np.array_equal(read_points(d / "p.xyz"), P)


def test_text_formats(tmp_path):
    (tmp_path / "a.xyz").write_text("# a comment\n1 2 3 9 9\n\n  4\t5 6\n# end\n")
    (tmp_path / "b.csv").write_text("x,y,z,label\n1.5,2,3,7\n-1e-3, 5, 6 ,8\n")
    (tmp_path / "c.txt").write_text("1;2;3\r\n4;5;6\r\n")
    assert read_points(tmp_path / "a.xyz").tolist() == [[1, 2, 3], [4, 5, 6]]
    assert read_points(tmp_path / "b.csv").tolist() == [[1.5, 2, 3], [-1e-3, 5, 6]]
    assert read_points(tmp_path / "c.txt").tolist() == [[1, 2, 3], [4, 5, 6]]


def test_obj_points_and_faces(tmp_path):
    text = ("# obj\nmtllib x.mtl\nv 0 0 0\nv 1 0 0 1.0\nvt 0.5 0.5\nv 1 1 0\nv 0 1 0 0.1 0.2 0.3\n"
            "vn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nv 0 0 1\nf -1 1 2\nf 2//1 3//1 5//1\n")
    (tmp_path / "m.obj").write_text(text)
    assert read_points(tmp_path / "m.obj").shape == (5, 3)
    V, F = read_mesh(tmp_path / "m.obj")
    assert F.tolist() == [[0, 1, 2], [0, 2, 3], [4, 0, 1], [1, 2, 4]]


def test_npy(tmp_path):
    np.save(tmp_path / "a.npy", PTS.astype(np.float32))
    np.save(tmp_path / "b.npy", np.hstack([PTS, PTS]))
    assert np.allclose(read_points(tmp_path / "a.npy"), PTS, atol=1e-6)
    assert np.array_equal(read_points(tmp_path / "b.npy"), PTS)


def expect_error(path, *words):
    with pytest.raises(ValueError) as info:
        read_points(path)
    message = str(info.value)
    assert str(path) in message
    for w in words:
        assert w in message.lower(), message
    return message


def test_huge_declared_vertex_count_fails_fast(tmp_path):
    for fmt in ("binary_little_endian", "ascii"):
        path = tmp_path / f"huge_{fmt}.ply"
        path.write_bytes(ply_header(fmt, 10 ** 12, [("x", "float"), ("y", "float"),
                                                     ("z", "float")]) + b"\0" * 120)
        expect_error(path, "10000000000", "truncated")


def test_truncated_and_broken_ply(tmp_path):
    rec, _ = mixed_vertices("<")
    head = ply_header("binary_little_endian", len(PTS), PROPS)
    (tmp_path / "t.ply").write_bytes(head + rec.tobytes()[:-7])
    expect_error(tmp_path / "t.ply", "truncated")
    (tmp_path / "h.ply").write_bytes(head[:40])
    expect_error(tmp_path / "h.ply", "end_header")
    (tmp_path / "g.ply").write_bytes(RNG.integers(0, 256, 4000).astype("u1").tobytes())
    expect_error(tmp_path / "g.ply", "not a ply")
    (tmp_path / "p.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 1\n"
                                     b"property float x\nproperty float y\nend_header\n1 2\n")
    expect_error(tmp_path / "p.ply", "x, y, z")
    (tmp_path / "w.ply").write_bytes(b"ply\nformat binary_middle_endian 1.0\nend_header\n")
    expect_error(tmp_path / "w.ply", "format")
    (tmp_path / "txt.ply").write_bytes(ply_header("ascii", 2, [("x", "float"), ("y", "float"),
                                                              ("z", "float")]) + b"1 2 3\n4 five 6\n")
    expect_error(tmp_path / "txt.ply", "five")
    (tmp_path / "short.ply").write_bytes(ply_header("ascii", 3, [("x", "float"), ("y", "float"),
                                                                ("z", "float")]) + b"1 2 3\n")
    expect_error(tmp_path / "short.ply", "truncated")


def test_broken_text_obj_npy(tmp_path):
    (tmp_path / "a.xyz").write_text("1 2 3\n4 oops 6\n")
    expect_error(tmp_path / "a.xyz", "oops")
    (tmp_path / "b.xyz").write_text("1 2\n3 4\n")
    expect_error(tmp_path / "b.xyz", "3 columns")
    (tmp_path / "c.csv").write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0")
    expect_error(tmp_path / "c.csv", "binary")
    (tmp_path / "d.xyz").write_text("# only comments\n")
    expect_error(tmp_path / "d.xyz", "no points")
    (tmp_path / "e.xyz").write_text("1 2 3\nnan 0 0\n")
    expect_error(tmp_path / "e.xyz", "nan")
    (tmp_path / "f.obj").write_text("v 1 2 3\nv 4 x 6\n")
    expect_error(tmp_path / "f.obj", "x")
    (tmp_path / "g.obj").write_text("v 1 2\n")
    expect_error(tmp_path / "g.obj", "fewer than 3")
    np.save(tmp_path / "h.npy", np.zeros((10, 2)))
    expect_error(tmp_path / "h.npy", "shape")
    np.save(tmp_path / "i.npy", PTS)
    (tmp_path / "i.npy").write_bytes((tmp_path / "i.npy").read_bytes()[:300])
    expect_error(tmp_path / "i.npy", ".npy")
    (tmp_path / "j.stl").write_text("solid")
    expect_error(tmp_path / "j.stl", "unsupported")
    with pytest.raises(OSError):
        read_points(tmp_path / "missing.xyz")


def test_bad_meshes(tmp_path):
    (tmp_path / "a.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(ValueError, match="vertex"):
        read_mesh(tmp_path / "a.obj")
    (tmp_path / "b.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2\n")
    with pytest.raises(ValueError, match="fewer than 3"):
        read_mesh(tmp_path / "b.obj")
    with pytest.raises(ValueError, match="exist"):
        write_mesh(tmp_path / "c.ply", np.zeros((3, 3)), [[0, 1, 3]])
    with pytest.raises(ValueError, match="unsupported"):
        write_mesh(tmp_path / "c.stl", np.zeros((3, 3)), [[0, 1, 2]])
