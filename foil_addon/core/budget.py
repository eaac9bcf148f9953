"""Memory a wrap will need, estimated before anything is allocated, and the refusal when it is
more than the machine should give (a clear ValueError instead of an out-of-memory kill).

The figures are peak resident memory measured on real runs by ``scripts/measure_memory.py``
(a fresh process per size, the difference between two sizes; NumPy 1.26, SciPy 1.15, Linux):

- ``BYTES_PER_POINT``: a cloud point during the simulation (the unit-frame copy, its k-d tree,
  the 16-neighbour query at start-up, the obstacles: strings, samples and their trees).
- ``BYTES_PER_VERTEX``: a foil vertex on the finest level (positions, velocities, topology,
  sparse operators and the semi-implicit solve, contact and self-collision queries, the
  contacts' neighbour lists).
- ``BYTES_PER_FRAME_VERTEX``: a vertex of one recorded frame: float32 x, y, z kept during the
  run and once more in ``WrapResult.frames`` (2 x 12 bytes, plus the float64 copy ``result()``
  maps through the levels) and, in Blender, a shape key holding 12 more (``shape_keys=True``).

Measured (2 cores, 23 GB): 3071 bytes per point (100k vs 400k points, a 42-vertex foil),
2130 bytes per foil vertex (10k vs 40k vertices, 2k points), 32.7 bytes per vertex per frame
(6 vs 76 frames of a 20k-vertex foil). The constants round these up.

The estimate is an upper bound on the recording (every frame counted at the final vertex count)
and a measured average for the rest; the ceiling leaves room for what it does not count.

When only the recording is too big, fewer frames are kept (``Estimate.max_frames``, never fewer
than ``MIN_FITTED_FRAMES``) rather than refusing the wrap: the result is the same foil with a
coarser animation, and its message says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import ceil
from types import SimpleNamespace

from .model.levels import SPLIT_GROWTH, plan_levels, planned_vertices
from .params import FoilParams

GIB = 1 << 30
DEFAULT_CEILING = 2 * GIB
BYTES_PER_POINT = 3500          # scripts/measure_memory.py: 3,071, and the enclosure guard's tables
BYTES_PER_VERTEX = 3000         # scripts/measure_memory.py: 2,130, and the contacts' neighbour
                                # lists (32 obstacles a vertex: 610 bytes more at the peak)
BYTES_PER_FRAME_VERTEX = 33     # measured 32.7: float32 xyz while running, in WrapResult.frames,
                                # and the float64 frame result() maps through the levels
SHAPE_KEY_BYTES_PER_VERTEX = 12  # Blender's float32 xyz per key point
MIN_FITTED_FRAMES = 20          # fewer frames than this are no animation: refuse instead


@dataclass(frozen=True)
class Estimate:
    points: int
    vertices: int          # final foil vertices
    frames: int            # recorded frames held at most
    stride: int            # iterations between recorded frames, once max_frames is reached
    simulation: int        # bytes: the foil and the cloud
    recording: int         # bytes: the frames (and shape keys, if counted)
    max_frames: int        # the recorder's cap: params.max_frames, or fewer to fit the ceiling

    @property
    def total(self) -> int:
        return self.simulation + self.recording

    def describe(self) -> str:
        return (f"{self.points:,} points, about {self.vertices:,} foil vertices, up to "
                f"{self.frames} frames (one every {self.stride} iteration(s)), about "
                f"{_size(self.total)} of memory")


def _size(n_bytes: float) -> str:
    return f"{n_bytes / GIB:.1f} GiB" if n_bytes >= GIB else f"{n_bytes / (1 << 20):.0f} MiB"


def final_vertices(n_points: int, params: FoilParams) -> int:
    """Vertices of the finest level at most: the core's own plan (it only needs the point count)
    and, with splits, the growth they may add. Splits stop at SPLIT_GROWTH times a level's
    planned count; a subdivision of a coarser level that reached its cap may start 3 above the
    next cap, and 4 e + 3 after an excess e, hence 4^levels - 1 in all."""
    plan = plan_levels(params, SimpleNamespace(points=range(n_points)))
    vertices = planned_vertices(plan, plan.subdivisions)
    if not params.split_length:
        return vertices
    return int(SPLIT_GROWTH * vertices) + 4 ** plan.subdivisions - 1


def recorded_frames(params: FoilParams, levels: int = 1) -> tuple[int, int]:
    """(frames, stride): the most frames held at once, and the stride the recording ends with.

    The recorder keeps one frame every ``record_every`` iterations (and one at the end of each
    level); past ``max_frames`` it drops every other frame and doubles the stride.
    """
    wanted = ceil(params.max_iterations / params.record_every) + 1 + levels
    stride = params.record_every
    while (ceil(params.max_iterations / stride) + 1 + levels > params.max_frames
           and stride < params.max_iterations):  # at most max_frames, or one frame per level
        stride *= 2
    return min(wanted, params.max_frames + 1), stride


def estimate(n_points: int, params: FoilParams | None = None, *, shape_keys: bool = False) -> Estimate:
    """What a wrap of ``n_points`` with ``params`` will need at its peak."""
    params = params or FoilParams()
    vertices = final_vertices(n_points, params)
    levels = plan_levels(params, SimpleNamespace(points=range(n_points))).subdivisions + 1
    frames, stride = recorded_frames(params, levels)
    per_frame_vertex = BYTES_PER_FRAME_VERTEX + (SHAPE_KEY_BYTES_PER_VERTEX if shape_keys else 0)
    return Estimate(points=n_points, vertices=vertices, frames=frames, stride=stride,
                    simulation=n_points * BYTES_PER_POINT + vertices * BYTES_PER_VERTEX,
                    recording=frames * vertices * per_frame_vertex, max_frames=params.max_frames)


def fitted_note(params: FoilParams, est: Estimate) -> str:
    """What the message of a run whose recording was cut to fit says, or ''."""
    if est.max_frames >= params.max_frames:
        return ""
    return (f"recorded at most {est.max_frames} frames instead of max_frames={params.max_frames} "
            f"to stay within the memory ceiling")


def check_memory(n_points: int, params: FoilParams | None = None, *,
                 ceiling: int | None = None, shape_keys: bool = False) -> Estimate:
    """The estimate, with fewer frames if that alone fits ``ceiling`` (None: ``DEFAULT_CEILING``
    as it is now, which the add-on's preferences set); else ValueError (before anything is
    allocated) saying how to fit."""
    params = params or FoilParams()
    ceiling = DEFAULT_CEILING if ceiling is None else ceiling
    est = estimate(n_points, params, shape_keys=shape_keys)
    if est.total <= ceiling:
        return est
    per_frame = est.recording / est.frames          # bytes of one frame at the final count
    cap = int((ceiling - est.simulation) // per_frame) - 1   # the recorder holds cap + 1 at most
    if cap >= MIN_FITTED_FRAMES:
        fitted = estimate(n_points, params.replace(max_frames=cap), shape_keys=shape_keys)
        if fitted.total <= ceiling:
            return fitted
    hints = []
    if n_points * BYTES_PER_POINT > ceiling / 2:
        hints.append(f"decimate the cloud to at most {int(ceiling / 2 / BYTES_PER_POINT):,} points")
    if est.recording > ceiling / 4:
        hints.append(f"lower max_frames (now {est.frames - 1}) or raise record_every")
    if est.vertices * BYTES_PER_VERTEX > ceiling / 4 or not hints:
        hints.append(f"lower target_vertices (now about {est.vertices:,})")
    raise ValueError(f"the wrap would need about {_size(est.total)} of memory, more than the "
                     f"{_size(ceiling)} allowed ({est.describe()}); " + ", or ".join(hints) + ".")
