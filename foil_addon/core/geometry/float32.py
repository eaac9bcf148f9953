"""The foil as Blender holds it: every coordinate rounded to float32, tested exactly.

Blender stores a mesh's vertices and every shape key in float32, and PLY files usually do too: a
foil free of self-intersection in float64 by 1e-9 need not be once rounded. Rounding moves each
coordinate by at most half a float32 step at its magnitude, so a vertex by at most sqrt(3)/2 steps
and every point of a face (an affine mix of its corners) by as much. Two faces that share no vertex
and are more than sqrt(3) steps apart therefore stay apart: ``clearance`` (CLEARANCE_STEPS) is what
the crossing guard keeps them (guards/crossings.py), and ``check`` is the judge that the result,
final mesh and recorded frames, passes as float32 (tests/core/test_float32.py).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .intersect import box_pair_chunks, degenerate_by_sign, face_boxes, pairs_intersect

CLEARANCE_STEPS = 4.0   # float32 steps at the cloud's magnitude: sqrt(3) would do for the final
                        # mesh; the rest covers the frames, whose coarse states are mapped onto
                        # the final topology in float64 and rounded once more
_WINDOW = 4             # frames whose boxes are swept together for one pair search
_CHUNK = 200_000        # candidate pairs per exact batch


def float32_step(magnitude: float) -> float:
    """The spacing of float32 numbers at ``magnitude`` (the largest absolute coordinate)."""
    magnitude = max(float(magnitude), np.finfo(np.float32).tiny)
    return float(2.0 ** (np.floor(np.log2(magnitude)) - 23))


def clearance(magnitude: float, scale: float) -> float:
    """The unit-frame gap (the cloud's coordinates divided by ``scale``) that keeps faces apart
    once the foil is rounded to float32 in the cloud's units, where coordinates reach
    ``magnitude``: CLEARANCE_STEPS float32 steps there. A cloud far from the origin gets a wider
    gap: its float32 steps are coarser."""
    return CLEARANCE_STEPS * float32_step(magnitude) / scale


def as_float32(positions: np.ndarray) -> np.ndarray:
    """The coordinates Blender holds (float32), as float64 for the exact test."""
    return np.asarray(positions, dtype=np.float32).astype(np.float64)


@dataclass(frozen=True)
class Float32Check:
    final_faces: np.ndarray     # faces of the final mesh that cross another or have no plane
    bad_frames: np.ndarray      # indices of recorded frames with such faces

    @property
    def valid(self) -> bool:
        return len(self.final_faces) == 0 and len(self.bad_frames) == 0

    def describe(self, n_frames: int) -> str:
        """'' if valid, else what a user reads in WrapResult.message."""
        if self.valid:
            return ""
        parts = []
        if len(self.final_faces):
            parts.append(f"{len(self.final_faces)} faces of the final foil")
        if len(self.bad_frames):
            parts.append(f"{len(self.bad_frames)} of {n_frames} recorded frames "
                         f"(first: frame {int(self.bad_frames[0])})")
        return ("Not valid as Blender holds it (float32): " + " and ".join(parts)
                + " intersect themselves once rounded to float32.")


def check(vertices: np.ndarray, faces: np.ndarray, frames: Iterable[np.ndarray] = ()) -> Float32Check:
    """The exact self-intersection test on ``vertices`` and each of ``frames`` (positions of the
    same mesh), all rounded to float32; faces without a plane there count as failures."""
    faces = np.asarray(faces, dtype=np.int64)
    final = as_float32(vertices)
    bad_faces = _failing_faces(final, faces)
    bad_frames = []
    frames = iter(frames)
    start = 0
    while True:
        batch = [as_float32(f) for f in itertools.islice(frames, _WINDOW)]
        if not batch:
            break
        bad_frames += [start + k for k in _failing_frames(batch, faces)]
        start += len(batch)
    return Float32Check(bad_faces, np.asarray(bad_frames, dtype=np.int64))


def _failing_faces(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    flat = degenerate_by_sign(V, F)
    hit = np.zeros(len(F), dtype=bool)
    for pairs in box_pair_chunks(*face_boxes(V, F), np.flatnonzero(~flat)):
        for s in range(0, len(pairs), _CHUNK):
            chunk = pairs[s:s + _CHUNK]
            hit[chunk[pairs_intersect(V, F, chunk)].ravel()] = True
    return np.flatnonzero(hit | flat)


def _failing_frames(batch: list[np.ndarray], F: np.ndarray) -> list[int]:
    """Which frames of ``batch`` fail: one pair search on the boxes swept over the batch, then in
    each frame the exact test on the pairs whose boxes overlap in it (until one is found). A frame
    with a face without a plane fails as it is, untested."""
    flat = [degenerate_by_sign(V, F) for V in batch]
    bad = [bool(f.any()) for f in flat]
    boxes = [face_boxes(V, F) for V in batch]
    lo = np.minimum.reduce([b[0] for b in boxes])
    hi = np.maximum.reduce([b[1] for b in boxes])
    for pairs in box_pair_chunks(lo, hi, np.arange(len(F))):
        for k, (V, (flo, fhi)) in enumerate(zip(batch, boxes)):
            if bad[k]:
                continue
            i, j = pairs[:, 0], pairs[:, 1]
            near = pairs[((flo[i] <= fhi[j]) & (flo[j] <= fhi[i])).all(axis=1)]
            for s in range(0, len(near), _CHUNK):
                if pairs_intersect(V, F, near[s:s + _CHUNK]).any():
                    bad[k] = True
                    break
    return [k for k, b in enumerate(bad) if b]
