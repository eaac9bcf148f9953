"""The default run's time budget: slots of runs, each with a deadline, and each run's limit."""

from __future__ import annotations

import statistics
import time

RESERVE_FACTOR = 2.0   # a run still to come is expected to take at most this many slot medians
MIN_LIMIT_S = 10.0


class Clock:
    """Cumulative tier deadlines: a tier may start runs until the sum of its and the earlier tiers'
    budgets has passed, so time a tier leaves unused passes on and an overrun never eats the run."""

    def __init__(self, budgets: dict):
        self.t0 = time.perf_counter()
        self.deadline = {}
        self.taken: dict[str, list[float]] = {}
        total = 0.0
        for name, b in budgets.items():
            total = None if (b is None or total is None) else total + b
            self.deadline[name] = total
        self.total = total

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def can_start(self, tier: str) -> bool:
        d = self.deadline.get(tier)
        return d is None or self.elapsed() < d

    def took(self, tier: str, seconds: float) -> None:
        """Record that a run of ``tier``'s slot took ``seconds`` (wall, worker start included)."""
        self.taken.setdefault(tier, []).append(seconds)

    def limit(self, timeout: float, tier: str | None = None, runs_left: int = 1) -> float:
        """A run's time limit: its nominal ``timeout``, cut so that the ``runs_left - 1`` runs after
        it in the same slot keep their time (one stuck run cannot take it all), and so that it ends
        by the end of the last slot. Never below 10 s.

        Each run still to come keeps an equal share of what is left, or, once the slot has runs
        on record, RESERVE_FACTOR times their median if that is less: most peers take a few
        seconds, and an equal share of a 240 s slot over 36 runs would cut the slow ones at 7 s
        although the slot ends with time to spare."""
        if self.total is None:
            return timeout
        t = min(timeout, self.total - self.elapsed())
        d = self.deadline.get(tier) if tier else None
        if d is not None and runs_left > 1:
            left = d - self.elapsed()
            share = min(timeout / 4, left / runs_left)
            reserve = share
            if self.taken.get(tier):
                reserve = min(share, RESERVE_FACTOR * statistics.median(self.taken[tier]))
            t = min(t, max(left - (runs_left - 1) * reserve, share))
        return max(MIN_LIMIT_S, t)
