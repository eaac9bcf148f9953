"""Coarse-to-fine plan and the per-level setup (obstacle set, time step, damping, pressure).

Everything here is in the unit frame (cloud scaled to unit bounding-box diagonal), which is what
makes the same cloud in millimetres or kilometres give the same shape.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from math import log

import numpy as np
import scipy.sparse as sp

from . import forces
from .cloud import Cloud
from ..geometry import float32
from ..geometry.mesh import Topology, edge_face_pairs, edge_lengths, face_edge_index, vertex_faces
from .obstacles import Obstacles, build_obstacles
from ..geometry.neighbour_list import NeighbourList
from ..params import FoilParams

COARSE_VERTICES = 1000          # vertices aimed at on the coarsest level
VERTICES_PER_POINT = 0.7        # final foil vertices per cloud point, by default: with the
                                # coarse levels' split rounds the 20k clouds end closer than at
                                # 0.75 without them, and sooner (docs/design.md, "Stretched
                                # edges are split"; at 0.5, 10-17% farther off)
AUTO_VERTICES = (2562, 100_000) # and the bounds of that default
STRING_STEP = 0.3               # strings are sampled every this many foil edges
CONTACT_THICKNESS = 0.01        # default contact thickness, in point spacings, and its floor in
MIN_CONTACT_THICKNESS = 1e-4    # the unit frame: the foil floats this far off the points, so it
                                # is a floor on the distance error (the enclosure guard, not the
                                # thickness, is what keeps points inside)
PRESSURE_LENGTH = 4.0           # unit pressure bends the foil to ~this many spacings (or edges)
SEMI_IMPLICIT_DT_FACTOR = 4.0   # the semi-implicit step is this many times the CFL bound
SEMI_IMPLICIT_DT_LIMIT = 100.0  # a user step beyond this many CFL bounds is refused: the
                                # linearised solve no longer describes the motion


@dataclass(frozen=True)
class Plan:
    resolution: int
    subdivisions: int
    target_vertices: int


@dataclass(frozen=True)
class Resolved:
    """FoilParams with every derived value filled in, unit frame."""

    pressure: float
    attraction: float
    stiffness: float
    mass: float
    rest_length_ratio: float
    tension_only: bool
    integrator: str
    damping: float | None
    time_step: float | None
    snapping_tolerance: float
    distance_factor_strength: float
    contact_thickness: float
    support_scale: float | None
    support_edge_factor: float
    self_collision: bool
    smoothing: float
    smoothing_interval: int
    smoothing_passes: int
    epsilon: float
    clearance: float = 0.0      # the gap sheets keep apart: float32-safe (``geometry.float32``)

    def in_cloud_units(self, params: FoilParams, scale: float) -> FoilParams:
        return replace(params, snapping_tolerance=self.snapping_tolerance * scale,
                       contact_thickness=self.contact_thickness * scale,
                       epsilon=self.epsilon * scale)


def resolve_params(p: FoilParams, cloud: Cloud) -> Resolved:
    d, s = cloud.spacing, cloud.scale
    return Resolved(
        pressure=p.pressure, attraction=p.attraction, stiffness=p.stiffness, mass=p.mass,
        rest_length_ratio=p.rest_length_ratio, tension_only=p.tension_only, integrator=p.integrator,
        damping=p.damping, time_step=p.time_step,
        snapping_tolerance=p.snapping_tolerance / s if p.snapping_tolerance else 0.5 * d,
        distance_factor_strength=p.distance_factor_strength,
        contact_thickness=(p.contact_thickness / s if p.contact_thickness
                           else max(CONTACT_THICKNESS * d, MIN_CONTACT_THICKNESS)),
        support_scale=p.support_radius / s if p.support_radius else None,
        support_edge_factor=3.0, self_collision=p.self_collision,
        smoothing=p.smoothing, smoothing_interval=p.smoothing_interval,
        smoothing_passes=p.smoothing_passes,
        epsilon=p.epsilon / s if p.epsilon else 2e-4,
        # Everything the foil reaches lies within a diagonal of the centre: that bounds the
        # magnitude of its coordinates in the cloud's units, where Blender rounds them.
        clearance=float32.clearance(float(np.abs(cloud.centre).max()) + s, s),
    )


def plan_levels(p: FoilParams, cloud: Cloud) -> Plan:
    """Final vertex count from the cloud, then as many quadrupling levels as reach it from ~1000."""
    n_points = len(cloud.points)
    target = p.target_vertices or int(np.clip(VERTICES_PER_POINT * n_points, *AUTO_VERTICES))
    if p.subdivisions is not None:
        subdivisions = p.subdivisions
    elif p.resolution is not None:
        subdivisions = max(0, round(log(max(target / p.resolution, 1.0)) / log(4.0)))
    else:
        subdivisions = max(0, round(log(max(target / COARSE_VERTICES, 1.0)) / log(4.0)))
    resolution = p.resolution or max(100, int(round(target / 4 ** subdivisions)))
    return Plan(resolution, subdivisions, target)


NEIGHBOUR_LIST_SIZE = 32         # obstacles listed per vertex (the support contact uses 16)
NEIGHBOUR_SKIN = 1.0            # mean edges a list reaches beyond a query's bound

SPLIT_GROWTH = 1.5              # splits bring a level to at most this many times its planned
                                # vertices (counting those the coarser levels' splits left it)
SPLIT_DEGREE = 9                # and give no vertex more neighbours than this
COARSE_SPLIT_ROUNDS = 3         # rounds of splits at a coarse level's checkpoint (the finest: 1)


def planned_vertices(plan: Plan, index: int) -> int:
    """Vertices of level ``index`` before any split: each midpoint subdivision of a closed triangle
    mesh turns V vertices into 4 V - 6."""
    vertices = plan.resolution
    for _ in range(index):
        vertices = 4 * vertices - 6
    return vertices


@dataclass
class Level:
    """One resolution of the foil: its topology and what the steps at this resolution use."""

    topo: Topology
    obstacles: Obstacles
    foil_spacing: float         # mean edge length at the start of the level (Appendix A's d)
    pressure: float
    dt: float
    damping: float
    around: np.ndarray | None = None    # faces around each vertex, for point-face contact
    edge_faces: np.ndarray | None = None  # (e, 2) the faces on each edge, for the fold guard
    stiffness_matrix: sp.csr_matrix | None = None
    neighbours: NeighbourList | None = None   # obstacles near each vertex, for the contacts
    cfl: float = np.inf                 # 2 / omega_max at the start of the level
    clearance: float = 0.0              # sheets sharing no vertex stay this far apart

    def time_step_problem(self, r: "Resolved") -> str:
        """Why the user's ``time_step`` (or damping) cannot be stable here, or ''."""
        if r.time_step is None:
            return ""
        euler = r.integrator == "euler"
        limit = self.cfl if euler else SEMI_IMPLICIT_DT_LIMIT * self.cfl
        damped = not euler or self.damping * self.dt / r.mass <= 2.0
        if self.dt <= limit and damped:
            return ""
        bound = "2/omega_max" if euler else f"{SEMI_IMPLICIT_DT_LIMIT:g} x 2/omega_max"
        why = "" if damped else (f", and damping x time_step / mass = "
                                 f"{self.damping * self.dt / r.mass:.3g} must stay below 2")
        return (f"stopped before the dynamics diverged: time_step={self.dt:.3g} is above the stable "
                f"bound {limit:.3g} ({bound} for this stiffness and mass{why}). Lower time_step, "
                f"or leave time_step and damping unset for the stable defaults.")

    def split_degree(self, r: "Resolved") -> int:
        """The largest vertex degree splits may create: SPLIT_DEGREE, or less where the user's
        explicit-Euler time step would no longer meet the CFL bound (which grows with the degree,
        ``forces.omega_max``)."""
        degree = max(SPLIT_DEGREE, int(self.topo.degree.max()))
        if r.time_step is None or r.integrator != "euler":
            return degree
        # omega_max^2 = 2 k D / m for the level's springs (k_ij / L_ij = k): dt <= 2 / omega_max.
        allowed = int(2.0 * r.mass / (r.stiffness * r.time_step ** 2))   # not a retreat's dt
        return max(int(self.topo.degree.max()), min(degree, allowed))

    def retime(self, r: "Resolved") -> None:
        """After splits: the CFL bound of the new topology, and the default explicit-Euler step
        and damping under it (a retreat's halving kept)."""
        rest = np.full(len(self.topo.edges), r.rest_length_ratio * self.foil_spacing)
        self.cfl = 2.0 / forces.omega_max(self.topo, rest, r.stiffness * rest, r.mass)
        if r.integrator == "euler" and r.time_step is None and self.dt > 0.9 * self.cfl:
            self.dt = 0.9 * self.cfl
            if r.damping is None:
                self.damping = min(2.0 * np.sqrt(r.stiffness * r.mass), r.mass / self.dt)

    def self_gap(self, mean_edge: float) -> float:
        return 0.75 * mean_edge

    @classmethod
    def build(cls, topo: Topology, x: np.ndarray, cloud: Cloud, r: Resolved, plan: Plan,
              index: int) -> "Level":
        mean_edge = float(edge_lengths(x, topo.edges).mean())
        # Every level rests on every point: a coarse level that saw only a subsample would let the
        # foil pass the other points, and no later level could bring them back outside.
        ids = np.arange(len(cloud.points))
        obstacles = build_obstacles(cloud.points, ids, STRING_STEP * mean_edge)
        rest = np.full(len(topo.edges), r.rest_length_ratio * mean_edge)
        omega = forces.omega_max(topo, rest, r.stiffness * rest, r.mass)
        cfl = 2.0 / omega
        if r.time_step is not None:
            dt = r.time_step
        elif r.integrator == "euler":
            dt = 0.9 * cfl
        else:
            dt = SEMI_IMPLICIT_DT_FACTOR * cfl
        if r.damping is not None:
            damping = r.damping
        else:
            critical = 2.0 * np.sqrt(r.stiffness * r.mass)
            damping = critical if r.integrator != "euler" else min(critical, r.mass / dt)
        level = cls(topo=topo, obstacles=obstacles, foil_spacing=mean_edge,
                    pressure=r.pressure / (PRESSURE_LENGTH * max(cloud.spacing, mean_edge)), dt=dt,
                    damping=damping, cfl=cfl, clearance=r.clearance,
                    neighbours=NeighbourList(obstacles.tree, NEIGHBOUR_LIST_SIZE,
                                             NEIGHBOUR_SKIN * mean_edge))
        level.set_topology(topo)
        return level

    def set_topology(self, topo: Topology) -> None:
        """Faces for this level, with the tables derived from them (the edge flips at the end
        change the faces, not the vertices)."""
        self.topo = topo
        self.around = vertex_faces(topo)
        self.edge_faces = edge_face_pairs(face_edge_index(topo), len(topo.edges))
        self.stiffness_matrix = None
