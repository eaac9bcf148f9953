"""How far a wrap has come and how long it has left: levels planned, iterations typical per level
and the measured time per iteration, so the bar reaches 100% when the run ends, never going back.

A run is ``plan.subdivisions + 1`` levels, coarse to fine; each is expected to take the iterations
typical of its place from the finest (``TYPICAL_RESTING``, or ``TYPICAL_AFLOAT`` where the coarse
levels float; measured with bench/bench_levels.py on the benchmark's clouds). A level's time per
iteration is measured while it runs; a level not reached yet is priced from the latest measured
one, scaled by its planned vertices to the power ``COST_EXPONENT`` (a step costs less than linearly
more on a bigger foil: fixed overheads).
Shown by tests/core/test_progress.py.
"""

from __future__ import annotations

from math import ceil

from .constraints import contact
from .model.levels import Plan, planned_vertices

# Iterations a level takes, from the finest back (the last entry stands for every coarser level):
# medians of bench/bench_levels.py on the benchmark's clean clouds, in bench/results/levels/. Over
# the 8 clouds at 2k (2 levels, resting on the points): the finest 33-45 (median 45: the settle
# ends it, simulation.SETTLED_CAP), the coarse 7-57 (47.5; it ends at 4 times its epsilon,
# contact.level_is_dense). Over the 6 at 20k (3 levels, the coarse ones floating,
# contact.floats): the finest 19-20 (19: it starts on the shape the level before landed on),
# the one before 14-40 (21.5), the first 7-65 (50).
# ``--replay`` shows how far the fraction strays from the share of time spent; it lags on runs
# much shorter than typical and jumps to 1 at their end.
TYPICAL_RESTING = (45, 48)
TYPICAL_AFLOAT = (19, 22, 50)
# The time per iteration of one level to the next (about 4x the vertices) grew 1.2-3.6x in the
# same runs, mostly 2.6-3.2x into the finest level: 4 ** 0.75 = 2.8.
COST_EXPONENT = 0.75
OVERRUN = 0.15          # a level past its typical count is expected to go on this share longer
MEASURED_AFTER = 2      # iterations of a level before its own time per iteration is used
BEFORE_END = 0.99       # the fraction shown is at most this until the run says it is done


class ProgressEstimate:
    """Fed one ``update(info, seconds)`` per step (``info``: the step's StepInfo, ``seconds``: how
    long it took); ``fraction`` (0..1, never decreasing, 1.0 exactly when ``info.done``) and
    ``eta`` (seconds left, None until a step was timed) follow."""

    def __init__(self, plan: Plan, max_iterations: int, n_points: int | None = None):
        """``n_points``: the cloud's, to tell a run whose coarse levels float (TYPICAL_AFLOAT)
        from one whose levels rest on the points (TYPICAL_RESTING, also when not given)."""
        self.levels = plan.subdivisions + 1
        self.table = (TYPICAL_AFLOAT if n_points is not None and plan.subdivisions > 0
                      and contact.level_floats(n_points, plan, plan.subdivisions - 1)
                      else TYPICAL_RESTING)
        self.vertices = [planned_vertices(plan, i) for i in range(self.levels)]
        self.max_iterations = max_iterations
        self.iteration = 0
        self.level = 0
        self.level_iterations = 0          # iterations of the current level so far
        self.level_seconds = 0.0
        self.seconds = 0.0                 # all steps so far
        self.cost: float | None = None     # seconds per iteration, measured on a foil of
        self.cost_vertices = 1             # this many vertices (the latest level timed)
        self.fraction = 0.0
        self.eta: float | None = None
        self.done = False

    def typical(self, level: int) -> int:
        back = self.levels - 1 - level
        return self.table[min(back, len(self.table) - 1)]

    def update(self, info, seconds: float) -> None:
        """One step seen. The step that ends a level reports the next level: its time and
        iteration count go to the level it ran on, its vertex count to the next."""
        if self.done:
            return
        self.seconds += seconds
        self.level_seconds += seconds
        self.level_iterations += 1
        self.iteration = info.iteration
        if self.cost is None or self.level_iterations >= MEASURED_AFTER:
            self.cost = self.level_seconds / self.level_iterations
            self.cost_vertices = self.vertices[self.level]
        if info.level != self.level:
            self.level, self.level_iterations, self.level_seconds = info.level, 0, 0.0
        self.vertices[self.level] = max(1, info.n_vertices)   # what it has (splits add some)
        if info.done:
            self.done, self.fraction, self.eta = True, 1.0, 0.0
            return
        self.eta = self.remaining_seconds()
        total = self.seconds + self.eta
        if total > 0:
            self.fraction = max(self.fraction, min(BEFORE_END, self.seconds / total))

    def remaining_iterations(self) -> list[int]:
        """Iterations still expected on each level from the current one on, within the run's
        ``max_iterations`` (where the run stops, wherever it is)."""
        left = max(0, self.max_iterations - self.iteration)
        out = []
        for level in range(self.level, self.levels):
            done = self.level_iterations if level == self.level else 0
            want = max(self.typical(level) - done, ceil(OVERRUN * done), 1)
            out.append(min(want, left))
            left -= out[-1]
        return out

    def remaining_seconds(self) -> float:
        if self.cost is None:
            return 0.0
        return sum(n * self.cost * (self.vertices[level] / self.cost_vertices) ** COST_EXPONENT
                   for level, n in zip(range(self.level, self.levels), self.remaining_iterations()))
