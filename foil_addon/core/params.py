"""Parameters of the foil model, named as in the paper.

Lengths given here are in the cloud's own units; ``None`` means "derive from the cloud" (the mean
nearest-neighbour spacing ``d`` or the bounding-box diagonal), which is what makes the same cloud in
millimetres or kilometres give the same shape. Internally the simulation runs on the cloud scaled to
unit diagonal, so the dimensionless knobs (pressure, stiffness, mass) mean the same at every scale.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from math import isfinite

INTEGRATORS = ("euler", "semi-implicit")


@dataclass(frozen=True)
class FoilParams:
    """The knobs of a wrap. Defaults work on clouds from 4 to 200,000 points."""

    # -- Foil (initial sphere, Section 3.1) -------------------------------------------------------
    resolution: int | None = None
    """Fibonacci-lattice vertices of the initial sphere (the coarsest level). None: from the cloud."""
    subdivisions: int | None = None
    """Midpoint-subdivision levels after the coarse level converges (each quadruples the faces).
    None: enough levels to reach ``target_vertices``."""
    target_vertices: int | None = None
    """Final foil vertex count aimed at when ``subdivisions`` is None. None: 0.75 per cloud point,
    between 2,562 and 100,000 (``levels.VERTICES_PER_POINT``)."""
    margin: float = 0.15
    """Initial sphere radius is (1 + margin) times the largest distance of a point from the centre."""

    # -- Physics (Section 2.1-2.2) ----------------------------------------------------------------
    pressure: float = 1.0
    """Contractive pressure p; face force p * n_f * A_f / 3 per vertex (dimensionless). Uniform
    where the foil rests on the cloud; ``attraction`` raises it where the foil is far off."""
    attraction: float = 3.0
    """Pressure that draws far-off foil in (our addition): at a vertex two foil edges or more from
    the nearest point or string the pressure is (1 + attraction) p, times the cosine between the
    inward normal and the direction to that point; from one edge to two it ramps up. Webs and fins
    that a uniform pressure leaves over gaps are drawn onto the cloud. 0: the paper's pressure."""
    stiffness: float = 1.0
    """Base spring stiffness k of k (|d| - L) / L (dimensionless, relative to the pressure)."""
    mass: float = 1.0
    """Mass m of each foil vertex."""
    rest_length_ratio: float = 0.8
    """Spring rest length L_ij as a fraction of the foil's current mean edge length (with
    ``tension_only``, of the edge's own length where that is shorter). Below 1 the springs are in
    tension, which keeps triangles even and the membrane taut between supports."""
    tension_only: bool = True
    """The foil is a shrink film (our addition): springs pull but never push back, and an edge
    shorter than the mean rests at ``rest_length_ratio`` of its own length, so crumpled foil keeps
    pulling instead of going slack. False: the paper's two-way Hooke springs, L_ij from the mean."""
    damping: float | None = None
    """Damping c of -c v. None: critical damping 2 sqrt(k m) of the stiffest spring, capped so c dt <= 1."""
    time_step: float | None = None
    """Time step dt. None: 0.9 of the CFL bound 2 / omega_max (omega_max by Gershgorin on k/m)."""
    integrator: str = "semi-implicit"
    """'euler' (the paper's explicit Euler: velocity, then position) or 'semi-implicit'
    (springs and damping implicit, linearised, one sparse solve per step)."""

    # -- Constraints (Section 3.3, Appendix A) ----------------------------------------------------
    snapping_tolerance: float | None = None
    """A free foil vertex closer than this to a cloud point snaps to it and becomes fixed
    (one vertex per point). None: 0.5 d."""
    distance_factor_strength: float = 1.0
    """Stiffness decay k_eff(r) = k / (1 + s r / d) with distance r from the nearest fixed vertex."""
    contact_thickness: float | None = None
    """Points are obstacles: the foil stays at least this far outside every point near it, so a
    point never ends up outside the foil. None: 0.01 d, at least 1e-4 of the bounding-box diagonal
    (our addition, see README)."""
    support_radius: float | None = None
    """Lateral reach of a contact: points within it must stay behind the vertex's tangent plane.
    None: 3 mean foil edges of the current level."""
    self_collision: bool = True
    """Keep non-adjacent parts of the foil apart (our addition: thin and flat clouds)."""

    # -- Smoothing and refinement (Section 3.4-3.5) -----------------------------------------------
    smoothing: float = 0.5
    """Laplacian smoothing factor lambda in (0, 1); tangential, fixed vertices excluded. 0: off."""
    smoothing_interval: int = 1
    """Apply smoothing every this many iterations."""
    smoothing_passes: int = 4
    """Umbrella passes per smoothing step (our addition; the paper makes one). A pass evens the
    triangles over about one ring of neighbours; where the sphere's lattice is stretched far
    across a flattened foil (sparse pins) one pass a step leaves it stretched when the run ends."""
    split_length: float = 1.5
    """Refinement between subdivisions (our addition): every ten iterations until the settle, an
    edge longer than this many times the level's mean edge at its start (or the point spacing,
    if larger) is split at its midpoint (the surface does not move), where the foil is stretched
    into concave parts and its long edges cut the corners. The foil ends with at most about half
    again its planned vertices. 0: off, the paper's uniform levels."""
    collapse_length: float = 0.8
    """Fins taken out (our addition): at the same checkpoints as the splits, on the finest level
    and the one before, an edge of foil pressed back to back against another sheet of foil (a
    fin: the two sheets over a gap open at both ends, such as between a rabbit's ears) that is
    shorter than this many times the level's mean edge is collapsed into its midpoint, where no
    recorded frame would fold or cross, so the fin loses its area and retracts. 0: off."""
    edge_flips: bool = True
    """When the run ends, trade the shared edge of two triangles that meet at a shallow angle for
    the other diagonal where that raises their smaller angle (our addition: better triangles,
    the same vertices; see README)."""
    min_angle: float = 15.0
    """Quality threshold (degrees) reported by the per-iteration validation."""

    # -- Convergence (Section 2.2.1) --------------------------------------------------------------
    epsilon: float | None = None
    """Stop a level when max |x_{t+1} - x_t| < epsilon. None: 2e-4 of the bounding-box diagonal."""
    max_iterations: int = 4000
    """Hard cap on iterations over all levels."""

    # -- Recording --------------------------------------------------------------------------------
    record_every: int = 1
    """Record one frame every this many iterations (the first and last are always recorded)."""
    max_frames: int = 400
    """Upper bound on recorded frames; the stride grows to respect it."""

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes) -> "FoilParams":
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)


def _positive(p: FoilParams, name: str, optional: bool = False) -> None:
    value = getattr(p, name)
    if value is None and optional:
        return
    _check(
        isinstance(value, (int, float)) and not isinstance(value, bool) and isfinite(value) and value > 0,
        f"FoilParams.{name} must be a finite number > 0, got {value!r}; "
        + ("leave it as None to derive it from the cloud." if optional else "use a positive value."),
    )


def validate(p: FoilParams) -> None:
    """Raise ValueError naming the parameter and the fix; called on construction."""
    for name in ("pressure", "stiffness", "mass"):
        _positive(p, name)
    for name in ("damping", "time_step", "snapping_tolerance", "contact_thickness", "epsilon",
                 "support_radius"):
        _positive(p, name, optional=True)
    for name in ("distance_factor_strength", "attraction"):
        value = getattr(p, name)
        _check(isinstance(value, (int, float)) and not isinstance(value, bool) and isfinite(value)
               and value >= 0, f"FoilParams.{name} must be a number >= 0, got {value!r}.")
    _check(
        isinstance(p.margin, (int, float)) and isfinite(p.margin) and 0 < p.margin <= 10,
        f"FoilParams.margin must be in (0, 10], got {p.margin!r}.",
    )
    _check(
        isinstance(p.rest_length_ratio, (int, float)) and 0 < p.rest_length_ratio <= 1.5,
        f"FoilParams.rest_length_ratio must be in (0, 1.5], got {p.rest_length_ratio!r}.",
    )
    _check(
        isinstance(p.smoothing, (int, float)) and 0 <= p.smoothing < 1,
        f"FoilParams.smoothing (Laplacian lambda) must be in [0, 1), got {p.smoothing!r}.",
    )
    _check(
        isinstance(p.split_length, (int, float)) and not isinstance(p.split_length, bool)
        and (p.split_length == 0 or 1.2 <= p.split_length <= 100),
        f"FoilParams.split_length (in mean edges) must be 0 (off) or in [1.2, 100], "
        f"got {p.split_length!r}; shorter would split the new halves again.",
    )
    _check(
        isinstance(p.collapse_length, (int, float)) and not isinstance(p.collapse_length, bool)
        and 0 <= p.collapse_length < 1,
        f"FoilParams.collapse_length (in mean edges) must be 0 (off) or in (0, 1), "
        f"got {p.collapse_length!r}; longer edges are not crumpled.",
    )
    _check(
        isinstance(p.min_angle, (int, float)) and 0 <= p.min_angle < 60,
        f"FoilParams.min_angle must be in [0, 60) degrees, got {p.min_angle!r}.",
    )
    for name, low in (("smoothing_interval", 1), ("smoothing_passes", 1), ("max_iterations", 1),
                      ("record_every", 1), ("max_frames", 2)):
        value = getattr(p, name)
        _check(isinstance(value, int) and not isinstance(value, bool) and value >= low,
               f"FoilParams.{name} must be an integer >= {low}, got {value!r}.")
    if p.resolution is not None:
        _check(isinstance(p.resolution, int) and 12 <= p.resolution <= 2_000_000,
               f"FoilParams.resolution must be an integer in [12, 2000000], got {p.resolution!r}.")
    if p.subdivisions is not None:
        _check(isinstance(p.subdivisions, int) and 0 <= p.subdivisions <= 6,
               f"FoilParams.subdivisions must be an integer in [0, 6], got {p.subdivisions!r}.")
    if p.target_vertices is not None:
        _check(isinstance(p.target_vertices, int) and 12 <= p.target_vertices <= 4_000_000,
               f"FoilParams.target_vertices must be an integer in [12, 4000000], "
               f"got {p.target_vertices!r}.")
    _check(p.integrator in INTEGRATORS,
           f"FoilParams.integrator must be one of {INTEGRATORS}, got {p.integrator!r}.")
