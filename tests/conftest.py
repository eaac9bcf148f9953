"""Fixtures shared by every suite that drives Blender (tests/blender, tests/robustness).

They live here, above both folders, so one session registers the add-on once whichever folders
run. bpy is imported only when a fixture is used: the core suites never load Blender.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def addon():
    """The add-on registered from the source tree; unregistered at the end (the bpy module hangs
    on exit while an operator class that has run is still registered)."""
    import foil_addon
    foil_addon.register()
    yield foil_addon
    foil_addon.unregister()


@pytest.fixture
def empty_file(addon):
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context
    bpy.ops.wm.read_homefile(use_empty=True)


_exit_status = 0


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """End the process once pytest has reported, if Blender was loaded: the bpy module can hang
    at interpreter exit (seen when modal-probe runs and Hypothesis tests share a session, even
    with every class unregistered), and a hung CI job reports nothing."""
    import os
    import sys
    if "bpy" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_exit_status)
