"""What floating the coarse levels off dense clouds saves (``contact.floats``): per level, the
iterations, the points the enclosure guard tests, those outside the step as proposed, and the
vertices put back, per iteration; with the coarse levels floating and with every level resting.

    PYTHONPATH=. .venv/bin/python bench/coarse_contact.py                # the 20k bunny, 2-3 min
    PYTHONPATH=. .venv/bin/python bench/coarse_contact.py --cloud l_prism --size 20000

Prints one markdown row per run and level (process seconds; one query thread).
"""

from __future__ import annotations

import time
from collections import defaultdict

from sampling import one_cloud  # bench/sampling.py (this script's folder)

from foil_addon.core import FoilSimulation
from foil_addon.core.constraints import contact
from foil_addon.core.guards.containment import Containment


def per_level(points) -> dict:
    """Per level: iterations, seconds, point tests, points outside at a guard's first test, and
    vertices put back."""
    rows = defaultdict(lambda: defaultdict(float))
    now = {"level": 0, "first": False}
    test, guard = Containment._test, Containment.guard

    def counted_test(self, x, ids, folded=None):
        found = test(self, x, ids, folded)
        row = rows[now["level"]]
        row["tests"] += len(ids)
        if now["first"]:
            row["outside"] += int((found.depth < -self.allowance).sum())
            now["first"] = False
        return found

    def counted_guard(self, x_old, x, skip, changed=None):
        now["first"] = changed is None
        back = guard(self, x_old, x, skip, changed)
        rows[now["level"]]["put back"] += int(back.sum())
        return back

    Containment._test, Containment.guard = counted_test, counted_guard
    try:
        sim = FoilSimulation(points)
        last = time.process_time()
        for info in sim.steps():
            row = rows[now["level"]]
            row["iterations"] += 1
            row["seconds"] += time.process_time() - last
            last, now["level"] = time.process_time(), info.level
    finally:
        Containment._test, Containment.guard = test, guard
    return rows


def main(argv=None) -> int:
    args, cloud = one_cloud(__doc__, argv)
    points = cloud["points"]
    default = contact.FLOAT_POINTS_PER_VERTEX
    print(f"# {args.cloud} {args.size}\n")
    print("| coarse levels | level | iterations | s | point tests / it | "
          "outside as proposed / it | vertices put back / it |")
    print("|---|---|---|---|---|---|---|")
    for label, threshold in (("resting", float("inf")), ("floating", default)):
        contact.FLOAT_POINTS_PER_VERTEX = threshold
        try:
            rows = per_level(points)
        finally:
            contact.FLOAT_POINTS_PER_VERTEX = default
        for level, row in sorted(rows.items()):
            n = row["iterations"]
            print(f"| {label} | {level} | {n:.0f} | {row['seconds']:.1f} | "
                  f"{row['tests'] / n:,.0f} | {row['outside'] / n:,.0f} | {row['put back'] / n:,.0f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
