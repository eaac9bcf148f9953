"""The paper's forces (Section 2.1) and the stability bound on the time step (Section 2.2.2).

Each function takes positions and static data and returns (n, 3) forces; none keeps state.
"""

from __future__ import annotations

import numpy as np

from ..geometry import parallel
from ..geometry.mesh import Topology
from ..geometry.vectors import cross, norms


def _stretch(length: np.ndarray, rest: np.ndarray, tension_only: bool) -> np.ndarray:
    """|d| - L, or only its positive part for springs that go slack instead of pushing."""
    stretch = length - rest
    return np.maximum(stretch, 0.0) if tension_only else stretch


def rest_lengths(lengths: np.ndarray, ratio: float, film: bool) -> np.ndarray:
    """L_ij = ratio times the mean edge (the paper's springs), and with ``film`` times the edge
    itself where it is shorter: like a shrink film, the foil then pulls wherever it is, also where
    it is already crumpled (slack springs let excess foil pile up into fins no force removes)."""
    mean = lengths.mean()
    return ratio * (np.minimum(lengths, mean) if film else np.full(len(lengths), mean))


def spring_forces(x: np.ndarray, topo: Topology, rest: np.ndarray, k_edge: np.ndarray,
                  tension_only: bool = False) -> np.ndarray:
    """Hooke springs: k_ij (|d| - L_ij) / L_ij along d = v_j - v_i, summed per vertex.

    ``tension_only``: a spring shorter than its rest length exerts nothing (a foil cannot carry
    compression; pushing springs make the membrane buckle into folds where it is squeezed).
    """
    d = x[topo.edges[:, 1]] - x[topo.edges[:, 0]]
    length = norms(d)
    magnitude = k_edge * _stretch(length, rest, tension_only) / rest
    f_edge = (magnitude / np.maximum(length, 1e-300))[:, None] * d
    return topo.edge_incidence @ f_edge


def spring_energy(x: np.ndarray, topo: Topology, rest: np.ndarray, k_edge: np.ndarray,
                  tension_only: bool = False) -> float:
    """Elastic energy whose negative gradient is ``spring_forces``: sum k (|d| - L)^2 / (2 L)."""
    length = norms(x[topo.edges[:, 1]] - x[topo.edges[:, 0]])
    return float(np.sum(k_edge * _stretch(length, rest, tension_only) ** 2 / (2.0 * rest)))


def pressure_forces(x: np.ndarray, topo: Topology, pressure: float) -> np.ndarray:
    """Uniform contractive pressure: -p n_f A_f / 3 on each corner of every face."""
    f = topo.faces
    a, b, c = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
    area_normal = 0.5 * cross(b - a, c - a)          # n_f A_f
    return topo.face_scatter @ (-pressure / 3.0 * area_normal)


def stiffness_decay(x: np.ndarray, topo: Topology, fixed: np.ndarray, spacing: float,
                    strength: float, radius: float) -> np.ndarray:
    """Appendix A: per-edge factor (1 + s r / d)^-1, r the distance to the nearest fixed vertex.

    ``r`` is capped at the radius of effectiveness R_e: beyond it the fixed vertices no longer
    matter, so the stiffness stays at its far value instead of vanishing on a large foil.
    """
    if strength == 0 or not fixed.any():
        return np.ones(len(topo.edges))
    r, _ = parallel.step_tree(x[fixed]).query(x, k=1, distance_upper_bound=radius,
                                              workers=parallel.workers(len(x)))
    r = np.minimum(r, radius)
    r_edge = 0.5 * (r[topo.edges[:, 0]] + r[topo.edges[:, 1]])
    return 1.0 / (1.0 + strength * r_edge / spacing)


def radius_of_effectiveness(spacing: float, strength: float, snapping_tolerance: float) -> float:
    """Appendix A: R_e = min(99 d / distance_factor_strength, snapping_tolerance)."""
    if strength == 0:
        return snapping_tolerance
    return min(99.0 * spacing / strength, snapping_tolerance)


def omega_max(topo: Topology, rest: np.ndarray, k_edge: np.ndarray, mass: float) -> float:
    """Gershgorin bound on the highest eigenfrequency of the linearised spring system.

    A spring's Hessian has norm k/L; each vertex row sums its own blocks and its neighbours', so
    lambda_max <= max_i 2 sum_{e at i} k_e / L_e and omega_max = sqrt(lambda_max / m).
    """
    per_edge = k_edge / rest
    row = np.abs(topo.edge_incidence) @ per_edge
    return float(np.sqrt(2.0 * row.max() / mass))
