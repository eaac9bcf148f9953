"""Point and mesh files: read clouds from .ply .xyz .txt .csv .obj .npy, read and write meshes.

Every problem with a file's content is a ValueError that names the file and what is wrong; a
missing or unreadable file is the usual OSError.
"""

from __future__ import annotations

import io
import re
import warnings
from pathlib import Path
from tokenize import TokenError

import numpy as np

from .plyio import read_ply, write_ply
from .textparse import fan_triangulate, split_rows

POINT_SUFFIXES = (".ply", ".xyz", ".txt", ".csv", ".obj", ".npy")
MESH_SUFFIXES = (".ply", ".obj")


def _fail(path, message):
    raise ValueError(f"{path}: {message}")


def _suffix(path, allowed) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in allowed:
        _fail(path, f"unsupported file type {suffix or '(none)'!r}; use one of {', '.join(allowed)}")
    return suffix


def _is_name(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return True
    return False


def _read_text_points(path) -> np.ndarray:
    """First three columns of a whitespace-, comma- or semicolon-separated table; '#' comments."""
    data = Path(path).read_bytes()
    if b"\0" in data:
        _fail(path, "binary data in a text point file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        _fail(path, "not a text file (invalid UTF-8)")
    text = re.sub(r"[,;]", " ", text)
    # A header of column names only (no numbers) is allowed as the first non-comment line.
    first = re.search(r"(?m)^[ \t]*([^#\s][^\n]*)$", text)
    if first is not None and all(_is_name(w) for w in first.group(1).split()):
        text = text[:first.start()] + text[first.end():]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "no data": reported below instead
            values = np.loadtxt(io.StringIO(text), dtype=np.float64, comments="#", ndmin=2,
                                usecols=(0, 1, 2))
    except ValueError as exc:
        if "invalid column index" in str(exc):
            _fail(path, f"need at least 3 columns (x y z) on every row: {exc}")
        _fail(path, f"bad numeric data: {exc}")
    return values if values.size else np.zeros((0, 3))


_V_LINE = re.compile(rb"(?m)^[ \t]*v[ \t]+(\S+)[ \t]+(\S+)[ \t]+(\S+)")
_ANY_V = re.compile(rb"(?m)^[ \t]*v[ \t]")
_F_LINE = re.compile(rb"(?m)^[ \t]*f[ \t]+([^\n#]*)")
_TAGS = re.compile(rb"(?m)^[ \t]*(v|f)[ \t]")


def _read_obj(path, want_faces: bool):
    data = Path(path).read_bytes()
    coords = _V_LINE.findall(data)
    if len(coords) != len(_ANY_V.findall(data)):
        _fail(path, "a 'v' line has fewer than 3 coordinates")
    try:
        V = np.array(coords, dtype=bytes).reshape(-1, 3).astype(np.float64)
    except ValueError as exc:
        _fail(path, f"bad vertex coordinate: {exc}")
    if not want_faces:
        return V, None
    lines = _F_LINE.findall(data)
    if not lines:
        return V, np.zeros((0, 3), dtype=np.int64)
    block = re.sub(rb"/\S*", b"", b"\n".join(lines))  # keep the vertex index of v/vt/vn
    idx, counts = split_rows(path, block, np.int64, "bad face index")
    if np.any(idx == 0):
        _fail(path, "face index 0 (OBJ indices start at 1)")
    if np.any(idx < 0):  # relative to the vertices read so far
        tags = np.array(_TAGS.findall(data)) == b"v"
        seen = np.cumsum(tags)[~tags]
        idx = np.where(idx < 0, np.repeat(seen, counts) + idx + 1, idx)
    return V, fan_triangulate(path, counts, idx - 1, len(V))


def _read_npy(path) -> np.ndarray:
    try:  # memory-mapped: a header that declares more than the file holds fails, allocates nothing
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, EOFError, SyntaxError, TypeError, TokenError) as exc:  # a corrupt header
        _fail(path, f"not a readable .npy array: {exc}")
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "biuf":
        _fail(path, "the .npy file must hold a numeric array")
    if arr.ndim != 2 or arr.shape[1] < 3:
        _fail(path, f"the array must have shape (N, 3) or (N, >=3), got {arr.shape}")
    return np.array(arr[:, :3], dtype=np.float64)


def _checked(path, P: np.ndarray) -> np.ndarray:
    if len(P) == 0:
        _fail(path, "the file contains no points")
    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        _fail(path, f"{int(bad.sum())} point(s) have NaN or infinite coordinates "
                    f"(first at row {int(np.argmax(bad))})")
    return np.ascontiguousarray(P, dtype=np.float64)


def read_points(path) -> np.ndarray:
    """(N, 3) float64 points of a point file; faces and extra columns are ignored."""
    suffix = _suffix(path, POINT_SUFFIXES)
    if suffix == ".ply":
        P = read_ply(path)[0]
    elif suffix == ".obj":
        P = _read_obj(path, want_faces=False)[0]
    elif suffix == ".npy":
        P = _read_npy(path)
    else:
        P = _read_text_points(path)
    return _checked(path, P)


def read_mesh(path):
    """(V (n, 3) float64, F (m, 3) int64) from .obj or .ply; polygons are split into fans."""
    suffix = _suffix(path, MESH_SUFFIXES)
    V, F = read_ply(path, want_faces=True) if suffix == ".ply" else _read_obj(path, True)
    return _checked(path, V), F


def write_mesh(path, V, F) -> None:
    """Write a triangle mesh as binary little-endian .ply or as .obj."""
    suffix = _suffix(path, MESH_SUFFIXES)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or not np.isfinite(V).all():
        _fail(path, f"vertices must be finite with shape (n, 3), got {V.shape}")
    F = F.reshape(-1, 3) if F.size else np.zeros((0, 3), dtype=np.int64)
    if len(F) and (F.min() < 0 or F.max() >= len(V)):
        _fail(path, "faces refer to vertices that do not exist")
    if suffix == ".ply":
        write_ply(path, V, F)
        return
    with open(path, "w", encoding="ascii") as fh:
        fh.write("# written by Foil\n")
        np.savetxt(fh, V, fmt="v %.17g %.17g %.17g")
        np.savetxt(fh, F + 1, fmt="f %d %d %d")
