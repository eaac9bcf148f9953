"""Blender-side tests: the bpy module (Blender 4.5 as a Python module), headless.

The ``addon`` and ``empty_file`` fixtures are in tests/conftest.py (tests/robustness uses them too);
helpers are in blhelpers.py. Without the ``bpy`` module (``pip install 'bpy==4.5.*'``) these tests
are not collected.
"""

from __future__ import annotations

from pathlib import Path

import pytest

try:
    import bpy
except ImportError:  # no Blender module in this Python: nothing here can run
    bpy = None
    collect_ignore_glob = ["test_bl_*.py"]
else:
    from blhelpers import SHARED_MODELS


@pytest.fixture
def shared_models() -> Path:
    if not (SHARED_MODELS / "stanford-bunny.obj").is_file():
        pytest.skip(f"../shared/models is absent ({SHARED_MODELS}); bunny test skipped")
    return SHARED_MODELS


