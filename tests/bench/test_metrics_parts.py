"""Components and handles of the benchmark's meshes (bench/metrics.py ``closed_parts``)."""

from __future__ import annotations

import os
import sys

import numpy as np

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

import metrics  # noqa: E402

from foil_testkit.testshapes import icosphere, together, torus_mesh  # noqa: E402


def test_closed_parts_count_shells_and_handles_beside_an_open_piece():
    sphere = icosphere(2)
    torus = torus_mesh(n_major=24, n_minor=12)
    open_triangle = (np.eye(3) + 5.0, np.array([[0, 1, 2]]))
    V, F = together(sphere, torus, torus, open_triangle)
    parts = metrics.closed_parts(F)
    assert parts == {"closed_components": 3, "closed_genus": 2}
    whole = metrics.measure(V, F, V, None, 10.0)
    assert whole["components"] == 4 and whole["genus"] is None      # not closed: no genus
    assert whole["closed_components"] == 3 and whole["closed_genus"] == 2
