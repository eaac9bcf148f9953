"""Vectorised parsing of whitespace-separated numeric rows and fan triangulation of polygons."""

from __future__ import annotations

import io
import re

import numpy as np


def _fail(path, message):
    raise ValueError(f"{path}: {message}")


def parse_rows(path, rows: list, ncols: int | None, first_line: int = 0):
    """Numbers from byte rows: (r, ncols) float64, or (flat values, counts per row) if ncols is None.

    Text in a numeric field raises ValueError naming the file and the row.
    """
    if ncols is not None:
        if not rows:
            return np.zeros((0, ncols))
        try:
            text = b"\n".join(rows).decode("ascii")
            values = np.loadtxt(io.StringIO(text), dtype=np.float64, comments=None, ndmin=2)
        except ValueError as exc:  # includes UnicodeDecodeError
            _fail(path, f"bad numeric data after line {first_line}: {exc}")
        if values.shape != (len(rows), ncols):
            _fail(path, f"expected {len(rows)} rows of {ncols} values after line {first_line}, "
                        f"got shape {values.shape}")
        return values
    return split_rows(path, b"\n".join(rows), np.float64, f"bad numeric data after line {first_line}")


def split_rows(path, block: bytes, dtype, what: str):
    """(flat values, counts per line) of the whitespace-separated numbers of ``block``'s lines.

    Shared by PLY list elements and OBJ faces. A token that is not a ``dtype`` number (text, or
    an integer beyond int64) raises ValueError starting with ``what``.
    """
    norm = re.sub(rb"[ \t\r\f\v]+", b" ", block)
    norm = re.sub(rb"(?m)^ | $", b"", norm)
    lines = np.array(norm.split(b"\n"))
    counts = np.where(np.char.str_len(lines) > 0, np.char.count(lines, b" ") + 1, 0)
    try:
        flat = np.array(norm.split(), dtype=bytes).astype(dtype)
    except (ValueError, OverflowError) as exc:
        _fail(path, f"{what}: {exc}")
    return flat, counts.astype(np.int64)


def fan_triangulate(path, counts: np.ndarray, flat: np.ndarray, n_vertices: int) -> np.ndarray:
    """Triangles (v0, vi, vi+1) of polygons given by their sizes and concatenated 0-based indices."""
    counts = np.asarray(counts, dtype=np.int64)
    if np.any(counts < 3):
        _fail(path, f"a face has fewer than 3 vertices (face {int(np.argmax(counts < 3))})")
    if len(flat) and (flat.min() < 0 or flat.max() >= n_vertices):
        bad = flat[(flat < 0) | (flat >= n_vertices)][0]
        _fail(path, f"face refers to vertex {int(bad)} but there are {n_vertices} vertices")
    start = np.cumsum(counts) - counts
    ntri = counts - 2
    poly = np.repeat(np.arange(len(counts)), ntri)
    k = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    s = start[poly]
    return np.stack([flat[s], flat[s + k], flat[s + k + 1]], axis=1).astype(np.int64)
