"""Where a foil run's time goes: wall clock per part of a step, per level, NumPy calls per step.

Wraps the simulation's parts in timers (exclusive time: a part nested in another is not counted
twice) and runs one benchmark cloud (bench/cases.py's seed, bench/run.py's make_cloud). Prints a
markdown table; ``--save FILE.npz`` keeps the mesh for bench/metrics.py, ``--cprofile N`` prints the
N costliest functions. Run it as a module from the repository root, so that the tree's own
``foil_addon`` is the one imported (before an editable install's)::

    OMP_NUM_THREADS=1 python -m bench.profile_step bunny 2000 [--noise 0.005] [--save out.npz] [--cpu]
    python -m bench.profile_step bunny 200000 --threads -1    # wall clock, every core
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import pstats
import sys
import time
from collections import defaultdict

import numpy as np

from bench import cases
from bench.sampling import make_cloud

TOTALS: dict = defaultdict(float)
CALLS: dict = defaultdict(int)
_STACK: list = []
CLOCK = [time.perf_counter]   # --cpu: time.process_time (a loaded machine)


def _timed(name, fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        _STACK.append(0.0)
        t0 = CLOCK[0]()
        try:
            return fn(*args, **kwargs)
        finally:
            spent = CLOCK[0]() - t0
            inner = _STACK.pop()
            TOTALS[name] += spent - inner
            CALLS[name] += 1
            if _STACK:
                _STACK[-1] += spent
    return wrapper


def _timed_generator(name, fn):
    """A generator's time is spent while it is iterated: time each next()."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        gen = _timed(name, fn)(*args, **kwargs)
        step = _timed(name, lambda: next(gen))
        while True:
            try:
                yield step()
            except StopIteration:
                return
    return wrapper


# (part, module under foil_addon.core, attribute): what a step calls, patched where the callers
# look them up (a module's attribute for ``module.name`` calls, the caller's own name otherwise).
PARTS = [
    ("forces", "model.forces", "rest_lengths"),
    ("forces", "model.forces", "pressure_forces"),
    ("forces", "model.forces", "spring_forces"),
    ("forces", "model.forces", "stiffness_decay"),
    ("forces", "model.integrate", "semi_implicit"),
    ("forces", "model.integrate", "explicit_euler"),
    ("forces", "model.integrate", "spring_laplacian"),
    ("forces", "constraints.attraction", "pressure_factor"),
    ("normals", "simulation", "vertex_normals"),
    ("smoothing", "constraints.contact", "tangential_smoothing"),
    ("smoothing", "simulation", "FoilSimulation._smoothing_weight"),
    ("self-collision", "constraints.contact", "self_collision"),
    ("contacts: support (k-d)", "constraints.contact", "support_contact"),
    ("contacts: point-face mend", "constraints.contact", "point_face_contact"),
    ("contacts: snap (k-d)", "constraints.contact", "snap"),
    ("crossing guard: close pairs", "guards.step_guard", "close_face_pairs"),
    ("crossing guard: test", "guards.step_guard", "crossing_guard"),
    ("crowded marks", "guards.step_guard", "mark_crowded"),
    ("fold guard", "guards.folds", "FoldGuard.__init__"),
    ("fold guard", "guards.folds", "FoldGuard.guard"),
    ("enclosure guard", "guards.containment", "Containment.guard"),
    ("enclosure survey", "guards.containment", "Containment.survey"),
    ("validate (exact self-intersection)", "simulation", "has_self_intersection"),
    ("validate (exact self-intersection)", "topology_changes", "has_self_intersection"),
    ("remesh: collapses", "remesh.collapse", "collapse_fin_edges"),
    ("remesh: facing vertices", "constraints.contact", "facing_vertices"),
    ("remesh: splits", "remesh.refine", "split_long_edges"),
    ("remesh: new topology", "topology_changes", "TopologyChanges._enter_topology"),
    ("level: build", "simulation", "FoilSimulation._enter_level"),
    ("final flip pass", "remesh.flips", "improve_by_flips"),
    ("recording", "simulation", "FoilSimulation._record"),
    ("result", "simulation", "FoilSimulation.result"),
]
HISTORY_PARTS = [("history tests: frames mapped", "TopologyChanges._history"),
                 ("history tests: supports", "TopologyChanges._supports")]


def _resolve(root, dotted):
    *path, last = dotted.split(".")
    obj = root
    for name in path:
        obj = getattr(obj, name)
    return obj, last


def install():
    import importlib
    for part, module, dotted in PARTS:
        owner, attr = _resolve(importlib.import_module("foil_addon.core." + module), dotted)
        if hasattr(owner, attr):
            setattr(owner, attr, _timed(part, getattr(owner, attr)))
    changes = importlib.import_module("foil_addon.core.topology_changes")
    for part, dotted in HISTORY_PARTS:
        owner, attr = _resolve(changes, dotted)
        setattr(owner, attr, _timed_generator(part, getattr(owner, attr))
                if attr == "_history" else _timed(part, getattr(owner, attr)))
    # Each history test is also timed as a whole (the frames' mapping is nested in it).
    from foil_addon.core.remesh import collapse, flips
    collapse._fails_in_frames = _timed("history tests: collapses", collapse._fails_in_frames)
    make = flips._crossing_in_frames
    flips._crossing_in_frames = lambda *a, **k: _timed("history tests: flips", make(*a, **k))
    return importlib.import_module("foil_addon.core.simulation")


class NumpyCounter:
    """C-level calls (ufuncs, array methods, numpy builtins) made while active, via setprofile."""

    BY_CALLER: dict = defaultdict(int)   # over every counted step: the foil function calling

    def __init__(self):
        self.count = 0

    def _caller(self, frame):
        while frame is not None and not frame.f_globals.get("__name__", "").startswith("foil_addon"):
            frame = frame.f_back
        return "?" if frame is None else f"{frame.f_globals['__name__'].split('.')[-1]}." \
            f"{frame.f_code.co_name}"

    def __call__(self, frame, event, arg):
        if event == "c_call":
            mod = getattr(arg, "__module__", None) or ""
            owner = getattr(arg, "__self__", None)
            if mod.startswith("numpy") or isinstance(owner, (np.ndarray, np.ufunc)) \
                    or type(owner).__module__.startswith("numpy"):
                self.count += 1
                self.BY_CALLER[self._caller(frame)] += 1


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("cloud")
    ap.add_argument("n", type=int)
    ap.add_argument("--noise", type=float, default=0.0)
    ap.add_argument("--save")
    ap.add_argument("--cprofile", type=int, default=0)
    ap.add_argument("--count-steps", type=int, default=0,
                    help="count NumPy calls over this many steps of the finest level")
    ap.add_argument("--no-parts", action="store_true", help="plain wall clock, no timers")
    ap.add_argument("--cpu", action="store_true", help="process time instead of wall clock")
    ap.add_argument("--threads", type=int, default=1,
                    help="parallel.QUERY_WORKERS (default 1, as the benchmark; -1 every core)")
    args = ap.parse_args(argv)
    if args.cpu:
        CLOCK[0] = time.process_time
    spec = next(c for c in cases.CLOUDS if c.name == args.cloud)
    cloud = make_cloud(spec, args.n, args.noise, cases.SEED)
    from foil_addon.core.geometry import parallel
    parallel.QUERY_WORKERS = args.threads
    sim_mod = install() if not args.no_parts else __import__(
        "foil_addon.core.simulation", fromlist=["x"])
    prof = cProfile.Profile() if args.cprofile else None
    t0 = CLOCK[0]()
    sim = sim_mod.FoilSimulation(cloud["points"])
    setup = CLOCK[0]() - t0
    per_level = defaultdict(lambda: [0, 0.0])
    counts = []
    if prof:
        prof.enable()
    while not sim.done:
        level = sim.level_index
        counter = None
        if (args.count_steps and level == sim.plan.subdivisions
                and len(counts) < args.count_steps and sim.iteration - sim.level_start > 5):
            counter = NumpyCounter()
            sys.setprofile(counter)
        t = CLOCK[0]()
        sim.step()
        if counter is not None:
            sys.setprofile(None)
            counts.append(counter.count)
        per_level[level][0] += 1
        per_level[level][1] += CLOCK[0]() - t
    t = CLOCK[0]()
    res = sim.result()
    per_level["result"] = [0, CLOCK[0]() - t]
    if prof:
        prof.disable()
    total = CLOCK[0]() - t0
    print(f"# {args.cloud} n={cloud['n']} noise={args.noise}: {total:.2f} s "
          f"({'process time' if args.cpu else 'wall clock'}) "
          f"(setup {setup:.2f} s), {sim.iteration} iterations, {len(res.vertices)} vertices, "
          f"converged={res.converged}, collapses={res.collapses}, flips={res.edge_flips}")
    print("\n| level | iterations | s | ms / iteration | vertices at end |")
    print("|---|---|---|---|---|")
    for level, (its, s) in per_level.items():
        if level == "result":
            continue
        print(f"| {level} | {its} | {s:.2f} | {1000 * s / max(its, 1):.1f} | |")
    if TOTALS:
        print("\n| part | s | share | calls |")
        print("|---|---|---|---|")
        accounted = sum(TOTALS.values())
        for part, s in sorted(TOTALS.items(), key=lambda kv: -kv[1]):
            print(f"| {part} | {s:.2f} | {100 * s / total:.1f}% | {CALLS[part]} |")
        print(f"| rest of step (glue) | {total - accounted:.2f} | "
              f"{100 * (total - accounted) / total:.1f}% | |")
    if counts:
        print(f"\nNumPy calls per finest-level step: median {int(np.median(counts))} "
              f"(min {min(counts)}, max {max(counts)}, {len(counts)} steps)")
        print("\n| calling function | NumPy calls per step |\n|---|---|")
        for name, c in sorted(NumpyCounter.BY_CALLER.items(), key=lambda kv: -kv[1])[:25]:
            print(f"| {name} | {c / len(counts):.0f} |")
    if args.save:
        np.savez(args.save, vertices=res.vertices, faces=res.faces, points=cloud["points"],
                 true_vertices=cloud["true_vertices"], true_faces=cloud["true_faces"],
                 diag=cloud["diag"], seconds=total, iterations=sim.iteration)
    if prof:
        print()
        pstats.Stats(prof).sort_stats("tottime").print_stats(args.cprofile)


if __name__ == "__main__":
    main()
