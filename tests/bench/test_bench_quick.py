"""The quick benchmark runs end to end and produces a sane table.

Runs ``bench/run.py --quick`` in a subprocess (the foil, CGAL 3D alpha wrapping and SciPy's convex hull on
2,000-point clouds), then checks the results file and the generated report. Skipped, with a message,
where the peers' venv is missing: install it with ``bash bench/setup.sh --quick``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BENCH = os.path.join(ROOT, "bench")
VENV_PYTHON = os.environ.get("BENCH_PYTHON") or os.path.join(ROOT, ".venv-bench", "bin", "python")
DEGENERATE = {"coplanar4"}  # a flat cloud: no hull, nothing to enclose


def _peers_missing() -> str | None:
    if not os.path.exists(VENV_PYTHON):
        return f"peer venv {VENV_PYTHON} not found: run `bash bench/setup.sh --quick` first"
    probe = subprocess.run([VENV_PYTHON, "-c", "import CGAL.CGAL_Alpha_wrap_3, scipy, numpy"],
                           capture_output=True, text=True, timeout=120)
    if probe.returncode:
        return "CGAL is not installed in the peer venv: run `bash bench/setup.sh --quick` " \
               f"({probe.stderr.strip().splitlines()[-1] if probe.stderr.strip() else 'import failed'})"
    return None


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    reason = _peers_missing()
    if reason:
        pytest.skip(reason)
    out = tmp_path_factory.mktemp("bench_quick")
    proc = subprocess.run([sys.executable, os.path.join(BENCH, "run.py"), "--quick", "--out", str(out),
                           "--python", VENV_PYTHON],
                          capture_output=True, text=True, timeout=420, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    with open(out / "results.json") as fh:
        results = json.load(fh)
    return out, results, proc.stdout


def _import_bench(name):
    if BENCH not in sys.path:
        sys.path.insert(0, BENCH)
    return __import__(name)


def test_every_case_and_method_has_a_row(quick_run):
    _, results, _ = quick_run
    cases = _import_bench("cases")
    expected = {(c.key, m) for c in cases.build("quick") for m in c.methods}
    got = {(r["case"], r["method"]) for r in results["rows"]}
    skipped = {s["case"] for s in results.get("skipped", [])}
    missing = {e for e in expected - got if e[0] not in skipped}
    assert not missing, f"rows missing from the results: {sorted(missing)}"
    for r in results["rows"]:
        assert r["status"] in ("ok", "failed", "not run"), r
        if r["status"] != "ok":
            assert r.get("reason"), f"a row that is not ok must say why: {r}"


def test_report_files_list_every_method(quick_run):
    out, results, stdout = quick_run
    report = _import_bench("report")
    bench_md = (out / "BENCHMARKS.md").read_text()
    summary = (out / "summary.md").read_text()
    assert (out / "figures" / "time_vs_points.png").stat().st_size > 1000
    for method in {r["method"] for r in results["rows"]}:
        label = report.LABELS[method]
        assert label in summary, f"{label} missing from summary.md"
        assert label in bench_md, f"{label} missing from BENCHMARKS.md"
    assert "| method |" in bench_md and "Machine and run" in bench_md
    assert "total" in stdout  # the console table was printed


def test_convex_hull_is_the_sane_floor(quick_run):
    _, results, _ = quick_run
    hulls = [r for r in results["rows"] if r["method"] == "hull" and r["cloud"] not in DEGENERATE]
    assert hulls
    for r in hulls:
        assert r["status"] == "ok", r
        m = r["metrics"]
        assert r.get("metrics_status") == "ok", r.get("metrics_status")
        assert m["closed"] and m["edge_manifold"] and m["vertex_manifold"] and m["oriented"], m
        assert m["components"] == 1 and m["genus"] == 0, m
        assert m["self_intersections"] == 0, m
        assert m["enclosed"] == 1.0, m
        assert m["faces"] == r["faces"] > 0
        assert r["time_s"] >= 0 and r["peak_kib"] > 0


def test_cgal_alpha_wrap_is_closed_and_encloses(quick_run):
    _, results, _ = quick_run
    rows = [r for r in results["rows"] if r["method"].startswith("cgal_wrap")]
    assert rows
    for r in rows:
        assert r["status"] == "ok", r
        m = r["metrics"]
        assert m["closed"] and m["oriented"], m
        assert m["enclosed"] >= 0.99, m
        assert 0 <= m["chamfer"] < 0.1 and m["chamfer"] <= m["hausdorff"] < 0.5, m


def test_foil_rows_are_reported(quick_run):
    _, results, _ = quick_run
    rows = [r for r in results["rows"] if r["method"] == "foil"]
    assert rows, "the foil must have a row for every quick cloud"
    for r in rows:
        if r["status"] == "ok":
            assert r["faces"] > 0 and r["time_s"] > 0
            assert r["extra"]["iterations"] >= 1
        else:
            assert r["reason"]


def test_report_shows_the_separate_scaling_series_when_the_run_skipped_it(tmp_path, monkeypatch):
    report = _import_bench("report")
    skipped = {"scaling": [{"target_vertices": t, "cloud": "sphere", "n": 200_000,
                            "status": "not run", "reason": "not in the default run"}
                           for t in (10_000, 40_000)]}
    separate = {"machine": {"commit": "abc1234"}, "total_s": 400.0, "scaling": [
        {"target_vertices": t, "cloud": "sphere", "n": 200_000, "status": "ok", "time_s": s,
         "vertices": t, "extra": {"final_vertices": t, "iterations": 60, "s_per_iteration": s / 60}}
        for t, s in ((10_000, 80.0), (40_000, 160.0))]}
    path = tmp_path / "results.json"
    monkeypatch.setattr(report, "SCALING_RESULTS", str(path))
    assert "not in the default run" in report.scaling_table(skipped)   # no separate series
    path.write_text(json.dumps(separate))
    table = report.scaling_table(skipped)
    assert "not in the default run" not in table and "| 40,000 | 40,000 | ok | 160" in table
    assert "time **0.5**" in table                              # 2x the time for 4x the vertices
    intro = report.scaling_intro(skipped)
    assert "separate, earlier run" in intro and "400 s" in intro
    assert "abc1234" not in intro, "docs name no commit: git log keeps what was"
    own = {"scaling": separate["scaling"][:1]}                  # a run's own series comes first
    assert "abc1234" not in report.scaling_intro(own)
