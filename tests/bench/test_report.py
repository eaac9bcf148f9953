"""BENCHMARKS.md is generated whole from a results.json: tables, method text and a reading computed
from the figures (bench/report.py, bench/reading.py), within 30 KB."""

from __future__ import annotations

import json
import os
import sys

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "bench")
if BENCH not in sys.path:
    sys.path.insert(0, BENCH)

import reading  # noqa: E402
import report  # noqa: E402

COMMITTED = os.path.join(BENCH, "results", "default", "results.json")


def _row(method, cloud, time_s, closed=True, self_x=0, genus=0, components=1, n=2000, status="ok",
         reason=None):
    metrics = {"faces": 100, "closed": closed, "edge_manifold": True, "vertex_manifold": True,
               "oriented": True, "self_intersections": self_x, "components": components,
               "genus": genus if closed else None, "enclosed": 1.0, "chamfer": 0.001,
               "hausdorff": 0.01, "min_angle_p5": 20.0}
    return {"case": f"{cloud}-{n}-clean", "cloud": cloud, "n": n, "noise": 0.0, "method": method,
            "tier": "2k", "status": status, "reason": reason, "time_s": time_s, "faces": 100,
            "metrics_status": "ok" if status == "ok" else None,
            "metrics": metrics if status == "ok" else None}


def _results(rows):
    return {"mode": "default", "command": "python bench/run.py", "total_s": 100.0, "methods_s": 80.0,
            "machine": {"commit": "abc", "cores": 2}, "rows": rows, "scaling": [],
            "ratios": [["foil", "cgal_wrap_4x", 2000]], "budgets": {"2k": 10}}


def test_the_reading_is_computed_from_the_run():
    rows = [_row("foil", c, 4.0) for c in ("sphere", "torus")]
    rows += [_row("cgal_wrap_4x", c, 1.0) for c in ("sphere", "torus")]
    rows += [_row("gn_volume", "sphere", 0.1, genus=89, components=7),
             _row("gn_volume", "torus", 0.1, genus=120, components=19),
             _row("shrinkwrap", "sphere", 0.01, self_x=30802), _row("shrinkwrap", "torus", 0.01),
             _row("gn_sdf", "sphere", None, status="not run", reason="unavailable: needs Blender 5")]
    text = reading.reading(_results(rows))
    assert "every run: Foil (2/2), CGAL alpha wrap 4d (2/2) and Blender Points to Volume (2/2)" in text
    assert "in some: Blender Shrinkwrap (1/2)" in text
    assert "Foil takes 4 times the time of CGAL alpha wrap 4d" in text
    assert "7 to 19 components, genus 89 to 120" in text
    assert "up to 30,802 self-intersecting face pairs" in text
    assert "Blender SDF grid: unavailable: needs Blender 5." in text


def test_benchmarks_md_is_generated_whole_and_small(tmp_path):
    with open(COMMITTED) as fh:
        results = json.load(fh)
    report.write_all(results, str(tmp_path))
    text = (tmp_path / "BENCHMARKS.md").read_text()
    assert len(text.encode()) <= 30_000, len(text.encode())
    assert reading.reading(results) in text and "LEAD" not in text
    assert "Points to Volume -> Volume to Mesh: radius 2d" in text      # the method text
    for method in {r["method"] for r in results["rows"]}:
        assert report.LABELS[method] in text
