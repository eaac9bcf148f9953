"""The inputs of a batch: every point file under IN_DIR, its output names, hash and size.

The client reads each file once here: its SHA-256 decides whether an earlier output can be kept
(``resume``) and its point count (an upper bound read from the bytes, never a parse) sizes the
workers' memory (``runner.memory_limit``). Shown by tests/batch/test_batch.py.
"""

from __future__ import annotations

import hashlib
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..fileio.pointio import POINT_SUFFIXES

FRAMES_SUFFIX = ".frames.npz"
RECORD_SUFFIX = ".foil.json"
_PLY_VERTICES = re.compile(rb"(?m)^element[ \t]+vertex[ \t]+(\d+)")


@dataclass(frozen=True)
class Job:
    """One input file and where its results go (absolute paths, so a worker needs no cwd)."""

    relative: str        # the input's path under IN_DIR, with '/' separators
    source: str
    mesh: str            # OUT_DIR/relative with the mesh suffix
    frames: str | None   # OUT_DIR/relative.frames.npz, when the frames are wanted
    record: str          # OUT_DIR/relative.foil.json: written last, it marks the file done
    sha256: str
    points: int          # at most this many points (``point_count_bound``)


def point_count_bound(path: Path, data: bytes) -> int:
    """Points the file holds at most, from its bytes: the PLY or .npy header, else its lines."""
    suffix = path.suffix.lower()
    if suffix == ".ply":
        found = _PLY_VERTICES.search(data[:65536])
        return int(found.group(1)) if found else len(data) // 12
    if suffix == ".npy":
        fmt = np.lib.format
        try:
            stream = io.BytesIO(data[:65536])
            version = fmt.read_magic(stream)
            read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape = read(stream)[0]
        except (ValueError, OSError, SyntaxError, TypeError):
            return len(data) // 12  # a corrupt header: the bytes would hold no more float32 xyz
        return int(shape[0]) if shape else 0
    if suffix == ".obj":
        return data.count(b"\nv ") + int(data.startswith(b"v "))
    return data.count(b"\n") + 1


def find_jobs(in_dir, out_dir, pattern: str = "*", mesh_suffix: str = ".ply",
              frames: bool = False) -> tuple[list[Job], list[tuple[str, str]]]:
    """(jobs sorted by path, [(relative path, why it cannot run)]) for the point files under
    ``in_dir`` matching ``pattern``; files inside ``out_dir`` are never inputs."""
    in_dir, out_dir = Path(in_dir).resolve(), Path(out_dir).resolve()
    if not in_dir.is_dir():
        raise ValueError(f"{in_dir}: not a folder")
    sources = sorted(p for p in in_dir.rglob(pattern)
                     if p.is_file() and p.suffix.lower() in POINT_SUFFIXES
                     and out_dir not in p.resolve().parents)
    jobs, refused, taken = [], [], {}
    for path in sources:
        relative = path.relative_to(in_dir).as_posix()
        stem = out_dir / Path(relative).with_suffix("")
        mesh = str(stem) + mesh_suffix
        if mesh in taken:
            refused.append((relative, f"its output {mesh} is also the output of {taken[mesh]}"))
            continue
        taken[mesh] = relative
        data = path.read_bytes()
        jobs.append(Job(relative=relative, source=str(path), mesh=mesh,
                        frames=str(stem) + FRAMES_SUFFIX if frames else None,
                        record=str(stem) + RECORD_SUFFIX,
                        sha256=hashlib.sha256(data).hexdigest(),
                        points=point_count_bound(path, data)))
    return jobs, refused
