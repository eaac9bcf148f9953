"""A pressure that grows where the foil is far from the cloud (beyond the paper).

A uniform pressure cannot tell foil resting on the points from a web spanning a gap: where two
sheets meet over a gap (under the bunny's ears, the top of the L prism's inner corner) they press
on each other, the forces cancel, and the web stays, as far as a tenth of the diagonal off the
surface. Scaling each vertex's pressure by how far it is from the nearest obstacle (a cloud point
or a string between points), and by how directly that obstacle lies behind it, draws such foil in
while leaving the foil that rests on the cloud (within an edge of an obstacle) at the paper's p.
"""

from __future__ import annotations

import numpy as np

from ..geometry import parallel
from ..geometry.vectors import dot


def pressure_factor(x: np.ndarray, normals: np.ndarray, free: np.ndarray, neighbours, obstacles,
                    edge: float, strength: float) -> np.ndarray:
    """(n,) factor on each vertex's pressure: 1 + strength w cos.

    ``w`` ramps from 0 at one foil edge ``edge`` from the nearest obstacle to 1 at two; ``cos`` is
    the cosine between the inward normal and the direction to that obstacle (negative where it
    lies in front, as across a fin: there the factor eases the pressure off, or reverses it).
    ``neighbours``: a ``NeighbourList`` over ``obstacles``.
    """
    factor = np.ones(len(x))
    ids = np.flatnonzero(free)
    if strength == 0 or len(ids) == 0:
        return factor
    # Within an edge of an obstacle the ramp is 0 whichever obstacle is nearest: the neighbour
    # lists answer that, and only the vertices they find nothing for need the full query.
    far = np.flatnonzero(~neighbours.any_within(x, ids, edge))
    if len(far) == 0:
        return factor
    ids = ids[far]
    gap, nearest = neighbours.tree.query(x[ids], workers=parallel.workers(len(ids)))
    ramp = np.clip(gap / edge - 1.0, 0.0, 1.0)
    towards = (obstacles[nearest] - x[ids]) / np.maximum(gap, 1e-300)[:, None]
    factor[ids] += strength * ramp * -dot(towards, normals[ids])
    return factor
