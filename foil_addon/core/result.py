"""What a wrap returns: the final foil, its recorded history on the final topology, diagnostics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .params import FoilParams

STAT_KEYS = ("iteration", "level", "max_displacement", "mean_nn_distance", "fixed_count",
             "min_angle", "energy")


@dataclass
class WrapResult:
    vertices: np.ndarray
    """(n, 3) float64 final positions, in the cloud's units."""
    faces: np.ndarray
    """(m, 3) int64 outward-oriented triangles."""
    frames: np.ndarray
    """(k, n, 3) float32 recorded states, all expressed on the final topology; frames[-1] == vertices."""
    fixed: np.ndarray
    """(n,) bool: vertices held on cloud points."""
    stats: dict = field(default_factory=dict)
    """Per recorded frame, arrays of equal length k: see STAT_KEYS."""
    converged: bool = False
    """The epsilon test was met at the finest level before max_iterations."""
    iterations: int = 0
    message: str = ""
    """Why the run stopped, in words a user can act on."""
    radius_of_effectiveness: float = 0.0
    """Appendix A: min(99 d / distance_factor_strength, snapping_tolerance), cloud units."""
    params: FoilParams | None = None
    """The parameters with every None resolved to the value used (cloud units)."""
    snapped_point: np.ndarray | None = None
    """(n,) int64 index of the cloud point each fixed vertex sits on, -1 for free vertices."""
    collapses: int = 0
    """Fin edges collapsed while the foil contracted (``FoilParams.collapse_length``)."""
    edge_flips: int = 0
    """Shared edges traded for the other diagonal when the run ended (``FoilParams.edge_flips``)."""
    valid_in_float32: bool | None = None
    """The final foil, rounded to float32 as Blender holds it, is free of self-intersection by
    the exact test (None: the run has not ended). When False, ``message`` says so.

    Every recorded frame can be checked the same way with ``geometry.float32.check``."""
    unguarded: np.ndarray | None = None
    """(N,) bool over the cloud points: those the enclosure guard had to let go (normally none).

    Every other point is inside the foil or within 1e-4 of the bounding-box diagonal of it."""
