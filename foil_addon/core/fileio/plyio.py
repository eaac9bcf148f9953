"""PLY reading (ascii, binary little and big endian) and binary PLY writing.

Every declared size is checked against the bytes (or lines) actually present before anything is
allocated, so a header that claims 10^12 vertices fails at once with a clear message.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .textparse import fan_triangulate, parse_rows

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_RUN_WINDOW = 4096


@dataclass
class _Element:
    name: str
    count: int
    props: list = field(default_factory=list)  # (name, type) or (name, (count_type, item_type))

    def has_lists(self) -> bool:
        return any(isinstance(t, tuple) for _, t in self.props)


def _fail(path, message):
    raise ValueError(f"{path}: {message}")


def _parse_header(path, data: bytes):
    if not data.startswith(b"ply"):
        _fail(path, "not a PLY file (it does not start with 'ply')")
    m = re.search(rb"(?m)^end_header[ \t]*\r?\n", data[:1 << 20])
    if m is None:
        _fail(path, "PLY header has no 'end_header' line (truncated or not a PLY file)")
    try:
        lines = data[:m.start()].decode("ascii").splitlines()
    except UnicodeDecodeError:
        _fail(path, "PLY header contains non-ASCII bytes")
    fmt, elements = None, []
    for number, line in enumerate(lines[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3:
            if words[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                _fail(path, f"unknown PLY format {words[1]!r} (header line {number})")
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            if not words[2].isdigit():
                _fail(path, f"bad element count {words[2]!r} (header line {number})")
            elements.append(_Element(words[1], int(words[2])))
        elif words[0] == "property" and elements:
            if len(words) == 3 and words[1] in _TYPES:
                elements[-1].props.append((words[2], _TYPES[words[1]]))
            elif (len(words) == 5 and words[1] == "list" and words[2] in _TYPES
                  and words[3] in _TYPES):
                elements[-1].props.append((words[4], (_TYPES[words[2]], _TYPES[words[3]])))
            else:
                _fail(path, f"unsupported property line {line.strip()!r} (header line {number})")
        else:
            _fail(path, f"unexpected PLY header line {line.strip()!r} (line {number})")
    if fmt is None:
        _fail(path, "PLY header has no 'format' line")
    return fmt, elements, m.end()


def _min_record_bytes(el: _Element) -> int:
    return sum(np.dtype(t[0] if isinstance(t, tuple) else t).itemsize for _, t in el.props)


def _binary_element(path, data, offset, el, endian):
    """Read one binary element: (scalar columns, {list name: (counts, flat)}, end offset)."""
    need = el.count * _min_record_bytes(el)
    if need > len(data) - offset:
        _fail(path, f"declares {el.count} '{el.name}' elements needing at least {need} bytes, "
                    f"but only {len(data) - offset} bytes follow the header (truncated file?)")
    if not el.has_lists():
        dt = np.dtype([(f"p{i}", endian + t) for i, (_, t) in enumerate(el.props)])
        rec = np.frombuffer(data, dt, el.count, offset)
        cols = {name: rec[f"p{i}"] for i, (name, _) in enumerate(el.props)}
        return cols, {}, offset + el.count * dt.itemsize
    # Variable-length records: read runs of records whose lists have the same lengths at once.
    cols = {name: [] for name, t in el.props if not isinstance(t, tuple)}
    lists = {name: ([], []) for name, t in el.props if isinstance(t, tuple)}
    done = 0
    while done < el.count:
        layout, pos = [], offset
        for i, (name, t) in enumerate(el.props):  # one record, to learn its list lengths
            if isinstance(t, tuple):
                ct = np.dtype(endian + t[0])
                if pos + ct.itemsize > len(data):
                    _fail(path, f"'{el.name}' element {done} is truncated")
                n = int(np.frombuffer(data, ct, 1, pos)[0])
                if n < 0:
                    _fail(path, f"'{el.name}' element {done} has a negative list length")
                layout += [(f"c{i}", ct), (f"v{i}", endian + t[1], (n,))]
                pos += ct.itemsize + n * np.dtype(t[1]).itemsize
            else:
                layout.append((f"p{i}", endian + t))
                pos += np.dtype(t).itemsize
        dt = np.dtype(layout)
        avail = min(el.count - done, _RUN_WINDOW, (len(data) - offset) // dt.itemsize)
        if avail < 1:
            _fail(path, f"'{el.name}' element {done} is truncated")
        rec = np.frombuffer(data, dt, avail, offset)
        same = np.ones(avail, dtype=bool)
        for i, (_, t) in enumerate(el.props):
            if isinstance(t, tuple):
                same &= rec[f"c{i}"] == rec[f"c{i}"][0]
        run = avail if same.all() else int(np.argmin(same))
        rec = rec[:run]
        for i, (name, t) in enumerate(el.props):
            if isinstance(t, tuple):
                lists[name][0].append(rec[f"c{i}"].astype(np.int64))
                lists[name][1].append(rec[f"v{i}"].reshape(-1))
            else:
                cols[name].append(rec[f"p{i}"])
        done += run
        offset += run * dt.itemsize
    cols = {k: np.concatenate(v) for k, v in cols.items()}
    lists = {k: (np.concatenate(c), np.concatenate(v)) for k, (c, v) in lists.items()}
    return cols, lists, offset


def _ascii_element(path, lines, first, el):
    """Read one ascii element from lines[first:first + count]: (columns, lists)."""
    rows = lines[first:first + el.count]
    if not el.has_lists():
        values = parse_rows(path, rows, len(el.props), first_line=first)
        return {name: values[:, i] for i, (name, _) in enumerate(el.props)}, {}
    kinds = [isinstance(t, tuple) for _, t in el.props]
    lead = kinds.index(True)  # scalars before the first list are read; anything after is skipped
    name = el.props[lead][0]
    flat, counts = parse_rows(path, rows, None, first_line=first)
    starts = np.cumsum(counts) - counts
    if np.any(counts <= lead):
        _fail(path, f"'{el.name}' line with too few values near line {first + 1} of the body")
    n = flat[starts + lead].astype(np.int64)
    if np.any(n < 0) or np.any(n > counts - lead - 1):
        _fail(path, f"'{el.name}' list length does not match its line near body line {first + 1}")
    cols = {el.props[i][0]: flat[starts + i] for i in range(lead)}
    take = np.repeat(starts + lead + 1 - (np.cumsum(n) - n), n) + np.arange(int(n.sum()))
    return cols, {name: (n, flat[take])}


def read_ply(path, want_faces: bool = False):
    """(vertices (n, 3) float64, faces (m, 3) int64 or None) from a PLY file."""
    data = Path(path).read_bytes()
    fmt, elements, offset = _parse_header(path, data)
    names = [e.name for e in elements]
    if "vertex" not in names:
        _fail(path, "PLY file has no 'vertex' element")
    lines = None
    if fmt == "ascii":
        body = data[offset:]
        n_lines = body.count(b"\n") + (0 if body.endswith(b"\n") else 1)
        total = 0
        for el in elements:  # one line per element: check each count before splitting anything
            total += el.count
            if total > n_lines:
                _fail(path, f"declares {el.count} '{el.name}' elements, one line each, but only "
                            f"{n_lines} lines follow the header (truncated file?)")
        lines = body.split(b"\n", total)[:total]
    endian = "<" if fmt == "binary_little_endian" else ">"
    vertices = face_lists = None
    line = 0
    for el in elements:
        wanted = el.name == "vertex" or (want_faces and el.name == "face")
        if fmt == "ascii":
            cols, lists = _ascii_element(path, lines, line, el) if wanted else ({}, {})
            line += el.count
        else:
            cols, lists, offset = _binary_element(path, data, offset, el, endian)
        if el.name == "vertex":
            if not all(k in cols for k in "xyz"):
                _fail(path, "the 'vertex' element has no x, y, z properties")
            vertices = np.stack([cols[k] for k in "xyz"], axis=1).astype(np.float64)
        elif el.name == "face" and want_faces:
            key = next((k for k in ("vertex_indices", "vertex_index") if k in lists), None)
            if key is None:
                _fail(path, "the 'face' element has no vertex_indices list")
            face_lists = lists[key]
        if vertices is not None and (face_lists is not None or not want_faces):
            break
    if not want_faces:
        return vertices, None
    if face_lists is None:
        return vertices, np.zeros((0, 3), dtype=np.int64)
    counts, flat = face_lists
    return vertices, fan_triangulate(path, counts, flat.astype(np.int64), len(vertices))


def write_ply(path, V: np.ndarray, F: np.ndarray) -> None:
    """Binary little-endian PLY with double coordinates and int triangle indices."""
    header = (f"ply\nformat binary_little_endian 1.0\ncomment written by Foil\n"
              f"element vertex {len(V)}\nproperty double x\nproperty double y\n"
              f"property double z\nelement face {len(F)}\n"
              "property list uchar int vertex_indices\nend_header\n").encode("ascii")
    rec = np.empty(len(F), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    rec["n"] = 3
    rec["i"] = F
    with open(path, "wb") as fh:
        fh.write(header)
        fh.write(np.ascontiguousarray(V, dtype="<f8").tobytes())
        fh.write(rec.tobytes())
