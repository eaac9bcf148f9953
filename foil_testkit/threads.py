"""Watching the core's thread pool in tests: how its batches are split, which threads run what."""

from __future__ import annotations

import threading

from foil_addon.core.geometry import parallel


def recorded_runs(monkeypatch) -> list[int]:
    """The number of parts of every ``parallel.run`` call from now on (nested calls too)."""
    parts = []
    real = parallel.run
    monkeypatch.setattr(parallel, "run", lambda fn, pieces: parts.append(len(pieces))
                        or real(fn, pieces))
    return parts


def threads_calling(monkeypatch, module, name: str) -> list[str]:
    """The names of the threads that call ``module.name`` from now on."""
    threads = []
    real = getattr(module, name)

    def recorded(*args, **kwargs):
        threads.append(threading.current_thread().name)
        return real(*args, **kwargs)
    monkeypatch.setattr(module, name, recorded)
    return threads
