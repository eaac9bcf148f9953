"""Persistent file handlers: a running wrap never outlives its file, and its live preview is never
saved into one.

- ``load_pre``: loading a file stops every running wrap cleanly first.
- ``save_pre``: the preview objects of running wraps are removed before the file is written (the
  next tick draws them again), so a file saved mid-run holds the scene as it was, not a
  half-contracted foil that no wrap owns.
- ``load_post``, ``undo_post``, ``redo_post``: previews no running wrap owns are removed: left in
  a file by an autosave or a crash, or brought back by undoing to a step pushed mid-run.
"""

from __future__ import annotations

import bpy
from bpy.app.handlers import persistent

from . import job


@persistent
def stop_wraps_on_load(*_args) -> None:
    job.stop_all("a file was loaded")


@persistent
def keep_previews_out_of_saves(*_args) -> None:
    job.drop_previews()


@persistent
def remove_stale_previews(*_args) -> None:
    job.remove_orphan_previews()


HANDLERS = (("load_pre", stop_wraps_on_load), ("save_pre", keep_previews_out_of_saves),
            ("load_post", remove_stale_previews), ("undo_post", remove_stale_previews),
            ("redo_post", remove_stale_previews))


def register() -> None:
    for name, handler in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if handler not in handlers:
            handlers.append(handler)


def unregister() -> None:
    for name, handler in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while handler in handlers:
            handlers.remove(handler)
