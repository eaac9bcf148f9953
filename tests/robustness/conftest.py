"""Robustness suites: hostile input, faults inside Blender, load and limits, security (issue 5).

Hypothesis profiles: ``ci`` (the default) is sized so that the whole folder runs in a few minutes
on a 2-core machine: small clouds, small foils, few iterations, a fixed seed, no example database.
``long`` (``HYPOTHESIS_PROFILE=long``) draws clouds up to 50,000 points and many more cases.
The sizes each profile draws are in robust_strategies.py. The Blender tests (``test_bl_*.py``) reuse the fixtures of tests/conftest.py and the helpers of
tests/blender/blhelpers.py; without the bpy module they are not collected.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=50, deadline=None, derandomize=True, database=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile(
    "long", max_examples=300, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

try:
    import bpy  # noqa: F401
except ImportError:
    collect_ignore_glob = ["test_bl_*.py"]
