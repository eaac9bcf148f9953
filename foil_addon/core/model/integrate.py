"""Time integrators: the paper's explicit Euler and a semi-implicit alternative.

Both advance (x, v) by one step under m a = f(x) - c v with fixed vertices held still, and both
return the new velocity; the caller applies the displacement cap and the constraints.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..geometry.vectors import norms


def explicit_euler(v: np.ndarray, force: np.ndarray, free: np.ndarray, mass: float, damping: float,
                   dt: float) -> np.ndarray:
    """Eq. (euler_velocity): v_{t+1} = v_t + dt (f - c v_t) / m (positions follow with v_{t+1})."""
    v_new = v + dt * (force - damping * v) / mass
    v_new[~free] = 0.0
    return v_new


def spring_laplacian(edge_incidence: sp.csr_matrix, k_over_rest: np.ndarray) -> sp.csr_matrix:
    """Isotropic linearisation K = B diag(k/L) B^T of the spring stiffness (one block per axis)."""
    return (edge_incidence @ sp.diags(k_over_rest) @ edge_incidence.T).tocsr()


def semi_implicit(v: np.ndarray, force: np.ndarray, free: np.ndarray, mass: float, damping: float,
                  dt: float, stiffness_matrix: sp.csr_matrix) -> np.ndarray:
    """Linearised backward Euler on springs and damping (Baraff-Witkin), pressure explicit.

    Solves (m + dt c + dt^2 K) dv = dt (f - c v - dt K v) with K the isotropic spring Laplacian,
    restricted to the free vertices; stable well past the explicit CFL bound.
    """
    rhs = dt * (force - damping * v - dt * (stiffness_matrix @ v))
    dv = block_cg(stiffness_matrix * (dt * dt), mass + dt * damping, rhs, free)
    v_new = v + dv
    v_new[~free] = 0.0
    return v_new


def block_cg(matrix: sp.csr_matrix, shift: float, rhs: np.ndarray, free: np.ndarray,
             rtol: float = 1e-3, max_iter: int = 40) -> np.ndarray:
    """Jacobi-preconditioned CG on (matrix + shift I) X = B for the three columns at once.

    Pinned rows and columns are masked out (their unknowns stay zero), which keeps the system SPD.
    """
    mask = free.astype(np.float64)[:, None]

    def apply(z: np.ndarray) -> np.ndarray:
        return (matrix @ (z * mask) + shift * z) * mask

    inv = (1.0 / (matrix.diagonal() + shift))[:, None] * mask
    x = np.zeros_like(rhs)
    r = rhs * mask
    z = inv * r
    p = z.copy()
    rz = np.einsum("ij,ij->j", r, z)
    target = rtol * np.sqrt(np.einsum("ij,ij->j", r, r)).max()
    for _ in range(max_iter):
        if np.sqrt(np.einsum("ij,ij->j", r, r)).max() <= target:
            break
        ap = apply(p)
        alpha = rz / np.maximum(np.einsum("ij,ij->j", p, ap), 1e-300)
        x += alpha * p
        r -= alpha * ap
        z = inv * r
        rz_new = np.einsum("ij,ij->j", r, z)
        p = z + (rz_new / np.maximum(rz, 1e-300)) * p
        rz = rz_new
    return x


def clip_rows(d: np.ndarray, cap: float) -> np.ndarray:
    """Scale rows of ``d`` longer than ``cap`` down to ``cap``: no vertex jumps past a contact."""
    length = norms(d)
    return d * np.minimum(1.0, cap / np.maximum(length, 1e-300))[:, None]
