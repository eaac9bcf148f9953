"""Hostile point files: every mutation of a valid file either reads as finite points or fails with
a ValueError naming the file; never another exception, and never memory beyond the file's size.

A valid file of each format (PLY ascii / binary little / big endian with faces, OBJ with faces,
XYZ, CSV, NPY) is truncated, overwritten with garbage, given text in a numeric field, or given a
header that declares more elements than the file holds.
"""

import re
import tracemalloc

import numpy as np
import pytest
from hypothesis import event, given, note, settings
from hypothesis import strategies as st

from foil_addon.core.fileio.pointio import read_mesh, read_points, write_mesh
from foil_testkit.testshapes import icosphere

V, F = icosphere(1)
FORMATS = ("ascii.ply", "little.ply", "big.ply", "mesh.obj", "points.xyz", "points.csv",
           "points.npy")
#: reading may use this many times the file's size (plus a fixed allowance), never more
MEMORY_FACTOR, MEMORY_ALLOWANCE = 64, 4 << 20


def valid_file(tmp_path, kind: str) -> bytes:
    path = tmp_path / kind
    if kind.endswith(".ply"):
        write_mesh(path, V, F)  # binary little endian; the others are rewritten from it
        if kind != "little.ply":
            fmt = "ascii" if kind.startswith("ascii") else "binary_big_endian"
            head = (f"ply\nformat {fmt} 1.0\nelement vertex {len(V)}\nproperty double x\n"
                    f"property double y\nproperty double z\nelement face {len(F)}\n"
                    "property list uchar int vertex_indices\nend_header\n").encode()
            if fmt == "ascii":
                body = "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in V)
                body += "".join(f"3 {a} {b} {c}\n" for a, b, c in F)
                return head + body.encode()
            rec = np.empty(len(F), dtype=[("n", "u1"), ("i", ">i4", (3,))])
            rec["n"], rec["i"] = 3, F
            return head + V.astype(">f8").tobytes() + rec.tobytes()
    elif kind.endswith(".obj"):
        write_mesh(path, V, F)
    elif kind.endswith(".npy"):
        np.save(path, V)
    else:
        sep = ", " if kind.endswith(".csv") else " "
        path.write_text("x,y,z\n" * kind.endswith(".csv")
                        + "".join(sep.join(map(repr, p)) + "\n" for p in V))
    return path.read_bytes()


def mutate(data: bytes, how: str, at: float, junk: bytes) -> bytes:
    cut = int(at * len(data))
    if how == "truncate":
        return data[:cut]
    if how == "overwrite":
        return data[:cut] + junk + data[cut + len(junk):]
    if how == "garbage":
        return junk * (1 + 2000 // max(len(junk), 1))
    if how == "text_in_number":
        numbers = list(re.finditer(rb"-?\d+(\.\d+)?(e-?\d+)?", data))
        if not numbers:
            return data
        m = numbers[int(at * (len(numbers) - 1))]
        return data[:m.start()] + b"five" + data[m.end():]
    # huge_count: a header that declares far more elements than the file holds
    return re.sub(rb"(element \w+ )\d+", lambda m: m.group(1) + b"%d" % (10 ** 6 + 10 ** 12 * (
        at > 0.5)), data, count=1 + (at > 0.25))


@pytest.fixture(scope="module", autouse=True)
def warm_readers(tmp_path_factory):
    """Read one valid file of each format first: imports and caches on first use are not the
    reader's allocations."""
    tmp = tmp_path_factory.mktemp("warm")
    for kind in FORMATS:
        valid_file(tmp, kind)
        (tmp / kind).write_bytes(valid_file(tmp, kind))
        read_points(tmp / kind)


def read_bounded(path, reader):
    """reader(path) under tracemalloc; fails if it allocated beyond the file's size."""
    size = path.stat().st_size
    tracemalloc.start()
    try:
        return reader(path)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak <= MEMORY_FACTOR * size + MEMORY_ALLOWANCE, (
            f"reading a {size}-byte file allocated {peak} bytes")


@settings(max_examples=6 * settings.default.max_examples)  # cheap cases: draw more
@given(kind=st.sampled_from(FORMATS),
       how=st.sampled_from(["truncate", "overwrite", "garbage", "text_in_number", "huge_count"]),
       at=st.floats(0, 1), junk=st.binary(min_size=1, max_size=64))
def test_a_mutated_file_reads_or_fails_clearly(tmp_path_factory, kind, how, at, junk):
    tmp = tmp_path_factory.mktemp("f")
    data = mutate(valid_file(tmp, kind), how, at, junk)
    path = tmp / kind
    path.write_bytes(data)
    note(f"{how} at {at}: {data[:200]!r}")
    readers = [read_points] + ([read_mesh] if kind.endswith((".ply", ".obj")) else [])
    for reader in readers:
        try:
            out = read_bounded(path, reader)
        except ValueError as exc:
            assert str(path) in str(exc), f"the message does not name the file: {exc}"
            event(f"{how}: refused")
            continue
        P = out[0] if reader is read_mesh else out
        assert P.ndim == 2 and P.shape[1] == 3 and len(P) and np.isfinite(P).all()
        if reader is read_mesh:
            assert out[1].ndim == 2 and out[1].shape[1] == 3
            assert not len(out[1]) or (out[1].min() >= 0 and out[1].max() < len(P))
        event(f"{how}: read")


@pytest.mark.parametrize("count", [10 ** 6, 10 ** 9, 10 ** 18, 10 ** 40])
@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("element", ["vertex", "face"])
def test_a_declared_count_beyond_the_file_is_refused_without_allocating_it(tmp_path, fmt, count,
                                                                           element):
    counts = {"vertex": 8, "face": 2, element: count}
    head = (f"ply\nformat {fmt} 1.0\nelement vertex {counts['vertex']}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {counts['face']}\n"
            "property list uchar int vertex_indices\nend_header\n").encode()
    path = tmp_path / "huge.ply"
    path.write_bytes(head + (b"0 0 0\n" * 8 + b"3 0 1 2\n" * 2 if fmt == "ascii" else b"\0" * 200))
    with pytest.raises(ValueError, match=str(count)):
        read_bounded(path, read_mesh)


@pytest.mark.parametrize("header", [
    b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n0 0 0\n",     # no properties
    b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nend_header\n" + b"\0" * 36,
    b"ply\nformat ascii 1.0\nelement vertex -3\nproperty float x\nend_header\n",
    b"ply\nformat ascii 1.0\nproperty float x\nelement vertex 1\nend_header\n1\n",
    b"ply\nformat ascii 2.0 extra\nend_header\n",
    b"ply\r\nformat ascii 1.0\r\nelement vertex 1\r\nproperty float x\r\nend_header\r\n1\r\n",
    b"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\n"
    b"property float z\nend_header\n1 0 0 0\n",
])
def test_wrong_headers_are_refused(tmp_path, header):
    path = tmp_path / "bad.ply"
    path.write_bytes(header)
    with pytest.raises(ValueError, match=re.escape(str(path))):
        read_bounded(path, read_points)
