"""Parameters of the foil model, named as in the paper, each declared once with its metadata.

Lengths given here are in the cloud's own units; ``None`` means "derive from the cloud" (the mean
nearest-neighbour spacing ``d`` or the bounding-box diagonal), which is what makes the same cloud in
millimetres or kilometres give the same shape. Internally the simulation runs on the cloud scaled to
unit diagonal, so the dimensionless knobs (pressure, stiffness, mass) mean the same at every scale.

Every field's range, unit, paper symbol, group and description is a ``Meta`` in the field's
metadata (``meta(name)``); validation, the Blender panel, both command lines and the README table
read it from there (tests/core/test_paramspec.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from math import isfinite

INTEGRATORS = ("euler", "semi-implicit")

#: the paper's groups of parameters, in order: (title, section)
GROUPS = (("Foil", "Section 3.1"), ("Physics", "Section 2.1-2.2"),
          ("Constraints", "Section 3.3, Appendix A"),
          ("Smoothing and Refinement", "Section 3.4-3.5"), ("Convergence", "Section 2.2.1"),
          ("Recording", ""))


@dataclass(frozen=True)
class Meta:
    """What a parameter means and allows. Bounds are inclusive unless ``*_open``; ``off`` is a
    value outside the range that switches the feature off; ``auto`` is what the UI shows when a
    field that may be None ("Auto") is set by hand."""

    group: str
    doc: str
    unit: str = ""
    paper: str = ""
    min: float | None = None
    max: float | None = None
    min_open: bool = False
    max_open: bool = False
    off: float | None = None
    soft_min: float | None = None
    soft_max: float | None = None
    length: bool = False        # a length in the cloud's units (scene units in Blender)
    auto: object = None
    precision: int = 4
    choices: tuple = ()

    @staticmethod
    def _number(x) -> str:
        return str(int(x)) if float(x).is_integer() and abs(x) >= 1e5 else f"{x:g}"

    def describe_range(self) -> str:
        """The allowed values in words, e.g. '(0, 10]' or '0 (off) or in [1.2, 100]'."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.min is None and self.max is None:
            return ""
        if self.max is None:
            text = f"> {self._number(self.min)}" if self.min_open else f">= {self._number(self.min)}"
        else:
            low = "(" if self.min_open else "["
            high = ")" if self.max_open else "]"
            text = f"in {low}{self._number(self.min)}, {self._number(self.max)}{high}"
        return f"{self._number(self.off)} (off) or {text}" if self.off is not None else text

    def contains(self, value) -> bool:
        if self.off is not None and value == self.off:
            return True
        if self.min is not None and (value <= self.min if self.min_open else value < self.min):
            return False
        return not (self.max is not None and (value >= self.max if self.max_open else value > self.max))


def param(default, **meta):
    """A FoilParams field with its ``Meta``."""
    return field(default=default, metadata={"foil": Meta(**meta)})


@dataclass(frozen=True)
class FoilParams:
    """The knobs of a wrap. Defaults work on clouds from 4 to 200,000 points."""

    # Foil (initial sphere)
    resolution: int | None = param(
        None, group="Foil", unit="vertices", paper="N (Fibonacci lattice)", min=12, max=2_000_000,
        soft_max=200_000, auto=642,
        doc="Fibonacci-lattice vertices of the initial sphere (the coarsest level). None: from "
            "the cloud.")
    subdivisions: int | None = param(
        None, group="Foil", unit="levels", paper="subdivide(f)", min=0, max=6, auto=2,
        doc="Midpoint-subdivision levels after the coarse level converges (each quadruples the "
            "faces). None: enough levels to reach target_vertices.")
    target_vertices: int | None = param(
        None, group="Foil", unit="vertices", min=12, max=4_000_000, soft_max=500_000, auto=20_000,
        doc="Final foil vertex count aimed at when subdivisions is None. None: 0.7 per cloud "
            "point, between 2,562 and 100,000.")
    margin: float = param(
        0.15, group="Foil", unit="fraction of the cloud radius", paper="R (sphere radius)",
        min=0.0, max=10.0, min_open=True, soft_max=1.0,
        doc="The initial sphere's radius is (1 + margin) times the largest distance of a point "
            "from the centre.")

    # Physics
    pressure: float = param(
        1.0, group="Physics", unit="dimensionless", paper="p", min=0.0, min_open=True,
        soft_max=10.0,
        doc="Contractive pressure p; face force p n_f A_f / 3 per vertex. Uniform where the foil "
            "rests on the cloud; attraction raises it where the foil is far off.")
    attraction: float = param(
        3.0, group="Physics", unit="dimensionless, 0 = the paper's uniform pressure", min=0.0,
        soft_max=10.0,
        doc="Pressure that draws far-off foil in (our addition): at a vertex two foil edges or "
            "more from the nearest point or string the pressure is (1 + attraction) p, times the "
            "cosine between the inward normal and the direction to that point; from one edge to "
            "two it ramps up. Webs and fins that a uniform pressure leaves over gaps are drawn "
            "onto the cloud. 0: the paper's pressure.")
    stiffness: float = param(
        1.0, group="Physics", unit="dimensionless", paper="k_ij", min=0.0, min_open=True,
        soft_max=10.0,
        doc="Base spring stiffness k of k (|d| - L) / L, relative to the pressure.")
    mass: float = param(
        1.0, group="Physics", unit="dimensionless", paper="m_i", min=0.0, min_open=True,
        soft_max=10.0, doc="Mass m of each foil vertex.")
    rest_length_ratio: float = param(
        0.8, group="Physics", unit="fraction of the mean edge length", paper="L_ij", min=0.0,
        max=1.5, min_open=True,
        doc="Spring rest length L_ij as a fraction of the foil's current mean edge length (with "
            "tension_only, of the edge's own length where that is shorter). Below 1 the springs "
            "are in tension, which keeps triangles even and the membrane taut between supports.")
    tension_only: bool = param(
        True, group="Physics",
        doc="The foil is a shrink film (our addition): springs pull but never push back, and an "
            "edge shorter than the mean rests at rest_length_ratio of its own length, so crumpled "
            "foil keeps pulling instead of going slack. False: the paper's two-way Hooke springs, "
            "L_ij from the mean.")
    damping: float | None = param(
        None, group="Physics", unit="dimensionless", paper="c", min=0.0, min_open=True,
        soft_max=20.0, auto=2.0,
        doc="Damping c of -c v. None: critical damping 2 sqrt(k m) of the stiffest spring, capped "
            "so c dt <= 1.")
    time_step: float | None = param(
        None, group="Physics", unit="dimensionless time", paper="Δt", min=0.0, min_open=True,
        soft_max=1.0, auto=0.05,
        doc="Time step dt. None: 0.9 of the CFL bound 2 / omega_max (omega_max by Gershgorin on "
            "k/m).")
    integrator: str = param(
        "semi-implicit", group="Physics", paper="explicit Euler (Section 2.2)", choices=INTEGRATORS,
        doc="'euler' (the paper's explicit Euler: velocity, then position) or 'semi-implicit' "
            "(springs and damping implicit, linearised, one sparse solve per step).")

    # Constraints
    snapping_tolerance: float | None = param(
        None, group="Constraints", unit="scene units", length=True,
        paper="snapping_tolerance (d_snap)", min=0.0, min_open=True, auto=0.01, precision=5,
        doc="A free foil vertex closer than this to a cloud point snaps to it and becomes fixed "
            "(one vertex per point). None: 0.5 d.")
    distance_factor_strength: float = param(
        1.0, group="Constraints", unit="dimensionless", paper="distance_factor_strength",
        min=0.0, soft_max=10.0,
        doc="Stiffness decay k_eff(r) = k / (1 + s r / d) with distance r from the nearest fixed "
            "vertex.")
    contact_thickness: float | None = param(
        None, group="Constraints", unit="scene units", length=True, min=0.0, min_open=True,
        auto=0.001, precision=6,
        doc="Points are obstacles: the foil stays at least this far outside every point near it, "
            "so a point never ends up outside the foil. None: 0.01 d, at least 1e-4 of the "
            "bounding-box diagonal (our addition).")
    support_radius: float | None = param(
        None, group="Constraints", unit="scene units", length=True, min=0.0, min_open=True,
        auto=0.05, precision=5,
        doc="Lateral reach of a contact: points within it must stay behind the vertex's tangent "
            "plane. None: 3 mean foil edges of the current level.")
    self_collision: bool = param(
        True, group="Constraints",
        doc="Keep non-adjacent parts of the foil apart (our addition: thin and flat clouds).")

    # Smoothing and refinement
    smoothing: float = param(
        0.5, group="Smoothing and Refinement", unit="lambda, 0 = off", paper="λ", min=0.0, max=1.0,
        max_open=True,
        doc="Laplacian smoothing factor lambda in (0, 1); tangential, fixed vertices excluded. "
            "0: off.")
    smoothing_interval: int = param(
        1, group="Smoothing and Refinement", unit="iterations", min=1, soft_max=100,
        doc="Apply smoothing every this many iterations.")
    smoothing_passes: int = param(
        4, group="Smoothing and Refinement", unit="passes per step", min=1, soft_max=20,
        doc="Umbrella passes per smoothing step (our addition; the paper makes one). A pass evens "
            "the triangles over about one ring of neighbours; where the sphere's lattice is "
            "stretched far across a flattened foil (sparse pins) one pass a step leaves it "
            "stretched when the run ends.")
    split_length: float = param(
        1.5, group="Smoothing and Refinement", unit="mean edges, 0 = off", min=1.2, max=100.0,
        off=0.0, soft_max=10.0,
        doc="Refinement between subdivisions (our addition): every ten iterations until the "
            "settle, an edge longer than this many times the level's mean edge at its start (or "
            "the point spacing, if larger) is split at its midpoint (the surface does not move), "
            "where the foil is stretched into concave parts and its long edges cut the corners. "
            "The foil ends with at most about half again its planned vertices. Shorter than 1.2 "
            "would split the new halves again. 0: off, the paper's uniform levels.")
    collapse_length: float = param(
        0.8, group="Smoothing and Refinement", unit="mean edges, 0 = off", min=0.0, max=1.0,
        max_open=True,
        doc="Fins taken out (our addition): at the same checkpoints as the splits, on the finest "
            "level and the one before, an edge of foil pressed back to back against another sheet "
            "of foil (a fin: the two sheets over a gap open at both ends, such as between a "
            "rabbit's ears) that is shorter than this many times the level's mean edge is "
            "collapsed into its midpoint, where no recorded frame would fold or cross, so the fin "
            "loses its area and retracts. 0: off.")
    edge_flips: bool = param(
        True, group="Smoothing and Refinement",
        doc="When the run ends, trade the shared edge of two triangles that meet at a shallow "
            "angle for the other diagonal where that raises their smaller angle (our addition: "
            "better triangles, the same vertices).")
    min_angle: float = param(
        15.0, group="Smoothing and Refinement", unit="degrees", paper="θ_min", min=0.0, max=60.0,
        max_open=True, doc="Quality threshold for reports: the demo counts the final faces with a smaller "
            "angle (the simulation does not read it; the per-frame minimum is in the stats).")

    # Convergence
    epsilon: float | None = param(
        None, group="Convergence", unit="scene units", length=True, paper="ε", min=0.0,
        min_open=True, auto=1e-4, precision=6,
        doc="Stop a level when max |x_{t+1} - x_t| < epsilon. The finest level also stops once "
            "its settle caps every step below epsilon / 2. None: 2e-4 of the bounding-box "
            "diagonal.")
    max_iterations: int = param(
        4000, group="Convergence", unit="iterations", min=1, soft_max=20_000,
        doc="Hard cap on iterations over all levels.")

    # Recording
    record_every: int = param(
        1, group="Recording", unit="iterations", min=1, soft_max=100,
        doc="Record one frame every this many iterations (the first and last are always "
            "recorded).")
    max_frames: int = param(
        400, group="Recording", unit="frames", min=2, soft_max=2000,
        doc="Upper bound on recorded frames; the stride grows to respect it.")

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes) -> "FoilParams":
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def meta(name: str) -> Meta:
    """The metadata of FoilParams field ``name``."""
    return _META[name]


def _kind(annotation: str) -> tuple[type, bool]:
    parts = [p.strip() for p in annotation.split("|")]  # postponed annotations are strings
    names = [p for p in parts if p != "None"]
    return {"int": int, "float": float, "bool": bool, "str": str}[names[0]], "None" in parts


_META = {f.name: f.metadata["foil"] for f in fields(FoilParams)}
#: field name -> (base type, may be None)
KINDS: dict[str, tuple[type, bool]] = {f.name: _kind(f.type) for f in fields(FoilParams)}


def _check_field(p: FoilParams, name: str) -> None:
    value, info = getattr(p, name), _META[name]
    kind, nullable = KINDS[name]
    if value is None and nullable:
        return
    if kind is bool:
        ok, want = type(value).__name__ in ("bool", "bool_"), "True or False"  # NumPy's too
    elif kind is str:
        ok, want = value in info.choices, info.describe_range()
    else:
        number = (isinstance(value, int) if kind is int else isinstance(value, (int, float)))
        ok = (number and not isinstance(value, bool) and isfinite(value) and info.contains(value))
        want = ("an integer " if kind is int else "a finite number ") + info.describe_range()
    if not ok:
        hint = " Leave it as None to derive it from the cloud." if nullable else ""
        raise ValueError(f"FoilParams.{name} must be {want.strip()}, got {value!r}.{hint}")


def validate(p: FoilParams) -> None:
    """Raise ValueError naming the parameter and the allowed values; called on construction."""
    for name in _META:
        _check_field(p, name)
