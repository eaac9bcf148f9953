"""Turn a benchmark's results.json into BENCHMARKS.md, summary.md and the time-against-points plot.

    python bench/report.py bench/results/full/results.json [--report-dir .]

bench/run.py calls ``write_all`` at the end of every run; this command only regenerates the report
from saved results (to change a table without rerunning the benchmark).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

from plot import plot_time_vs_points  # noqa: E402
from reading import reading  # noqa: E402
from tables import (LABELS, ORDER, _case_sort_key, _mib, _num, _pct, _secs, _status_text,  # noqa: E402,F401
                    coverage_table, failures_list, foil_table, ratio_lines, summary_table, tier_section,
                    tiers_of)


def fit_slope(xs, ys):
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x and y and x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    if sxx == 0:
        return None
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx


SCALING_RESULTS = os.path.join(HERE, "results", "scaling", "results.json")
SCALING_COMMAND = "python bench/run.py --all --methods foil --clouds none --out bench/results/scaling"


def scaling_runs(results) -> tuple[list, dict | None]:
    """The scaling rows to report and the separate run they come from (None: this run's own).

    The default run skips the series (it would not fit in 20 minutes); then the last series run on
    its own (SCALING_COMMAND) is shown, named as such, rather than a table of 'not run'."""
    own = results.get("scaling") or []
    if any(r.get("status") == "ok" for r in own) or not os.path.exists(SCALING_RESULTS):
        return own, None
    with open(SCALING_RESULTS) as fh:
        separate = json.load(fh)
    return (separate.get("scaling") or own), separate


def scaling_intro(results) -> str:
    sc, separate = scaling_runs(results)
    first = sc[0] if sc else {}
    text = (f"The foil on the {first.get('cloud', '?')} cloud ({_num(first.get('n'))} points) with "
            "`FoilParams(target_vertices=...)`; time and memory only.")
    if separate is not None:
        text += (f" This run did not include the series: the figures are from a separate, earlier "
                 f"run (`{SCALING_COMMAND}`, {separate.get('total_s', 0):.0f} s; its core may be "
                 f"older than this run's: rerun it to compare).")
    return text


def scaling_table(results) -> str:
    sc, _ = scaling_runs(results)
    if not sc:
        return "_No scaling run._"
    lines = ["| target vertices | final vertices | status | time s | iterations | ms / iteration "
             "| peak MiB | peak increase MiB |", "|---|---|---|---|---|---|---|---|"]
    xs, ts, ms = [], [], []
    for r in sc:
        e = r.get("extra") or {}
        ok = r.get("status") == "ok"
        spi = e.get("s_per_iteration")
        inc = r.get("peak_increase_kib")
        lines.append("| " + " | ".join([
            _num(r.get("target_vertices")), _num(e.get("final_vertices") or r.get("vertices")),
            "ok" if ok else _status_text(r), _secs(r.get("time_s")), _num(e.get("iterations")),
            _num(spi * 1000 if spi else None), _num(_mib(r)), _num(inc / 1024 if inc else None),
        ]) + " |")
        if ok:
            xs.append(e.get("final_vertices") or r.get("vertices"))
            ts.append(r.get("time_s"))
            ms.append(inc / 1024 if inc else None)
    st, sm = fit_slope(xs, ts), fit_slope(xs, ms)
    spi = [((r.get("extra") or {}).get("final_vertices") or r.get("vertices"),
            (r.get("extra") or {}).get("s_per_iteration")) for r in sc if r.get("status") == "ok"]
    si = fit_slope([a for a, _ in spi], [b for _, b in spi])
    lines.append("")
    off = [r for r in sc if r.get("status") == "ok" and r.get("target_vertices")
           and abs(((r.get("extra") or {}).get("final_vertices") or r.get("vertices") or 0)
                   / r["target_vertices"] - 1) > 0.1]
    if off:
        lines.append("**Warning:** the foil's final vertex count is more than 10% off the target in "
                     f"{len(off)} of these runs, so the slope is against what it actually produced.")
        lines.append("")
    lines.append(f"Fitted log-log slope against final vertices: time **{_num(st)}**, time per "
                 f"iteration **{_num(si)}**, peak memory increase **{_num(sm)}** (1 = linear; the "
                 "iteration count depends on the cloud and the level schedule, the time per iteration "
                 "is the cost of one step).")
    return "\n".join(lines)


# -- documents ------------------------------------------------------------------------------------------

def machine_block(results) -> str:
    m = results["machine"]
    v = m.get("worker_versions") or {}
    pk = ", ".join(f"{k} {v[k]}" for k in ("numpy", "scipy", "cgal", "open3d", "pymeshlab", "matplotlib")
                   if k in v)
    return "\n".join([
        f"- CPU: {m.get('cpu', 'unknown')}, {m.get('cores')} cores visible, "
        f"{m.get('ram_gib', '?')} GiB RAM; {m.get('platform')}",
        f"- Workers: Python {v.get('python', '?')} ({m.get('worker_python')}); {pk}",
        *([f"- Blender's tools: Python {b.get('python', '?')} ({m.get('project_python')}); "
           f"bpy {b.get('bpy', '?')}"] if (b := m.get("project_versions")) else []),
        f"- Orchestrator: Python {m.get('python')}; "
        f"{(results.get('settings') or {}).get('threads', 1)} thread(s) per method "
        "(OMP/OpenBLAS/MKL_NUM_THREADS and PyMeshLab's own setting)",
        f"- Command: `{results.get('command')}`; {results.get('total_s', 0):.0f} s in all, of which "
        f"{results.get('methods_s', 0):.0f} s of timed runs"
        + (f"; the figures of {results['resumed_figures']} meshes were completed afterwards with "
           f"`python bench/run.py --resume-figures bench/results/{results.get('mode')}` (untimed, no "
           "method rerun)" if results.get("resumed_figures") else ""),
    ])


def summary_md(results) -> str:
    mode = results.get("mode")
    m = results["machine"]
    ratio = ratio_lines(results)
    parts = [
        f"<!-- generated by bench/report.py from a {mode} run; rerun `python bench/run.py` -->",
        summary_table(results), "",
        f"One run, the same clouds ({m.get('cpu', 'unknown CPU')}, {m.get('cores')} cores, "
        f"{(results.get('settings') or {}).get('threads', 1)} thread per method); medians of the runs "
        "that finished ('ran': finished / started); valid: closed, oriented, manifold, no "
        "self-intersection; Chamfer over the bounding-box diagonal. Details: BENCHMARKS.md.",
    ]
    against_cgal = [line for line in ratio if "/ CGAL alpha wrap 4d" in line and "| 0 |" not in line]
    if against_cgal:
        parts += ["", "| speed ratio | points | clouds | geometric mean | min | max |",
                  "|---|---|---|---|---|---|", *against_cgal]
    return "\n".join(parts) + "\n"


def method_text() -> str:
    """The parameters of every method, as bench/methods.py and bench/blender_methods.py state them
    (their docstrings' bullet lists, so they are written once)."""
    import blender_methods
    import methods

    out = []
    for doc in (methods.__doc__, blender_methods.__doc__):
        if doc is blender_methods.__doc__:
            out.append("- Blender's tools (`bench/blender_methods.py`, in the project's Python with bpy):")
        bullets = doc[doc.index("\n* "):].split("\n\n")[0].strip()
        bullets = bullets.split("* Blender's own tools")[0].strip()   # said in full by the second
        bullets = re.sub(r"\n\s+", " ", bullets).replace("``", "`").replace("* ", "- ")
        out.append(bullets if doc is methods.__doc__ else "  " + bullets.replace("\n", "\n  "))
    return "\n".join(out)


HOW_MEASURED = [
    "- Each method runs in its own worker process (`bench/worker.py`), one at a time, the figures "
    "of all meshes afterwards (untimed). **Time** is the library call itself (normal estimation "
    "included where the method needs normals; conversion to and from the library's own types "
    "excluded, saved as `convert_s` in results.csv); **peak MiB** is the worker's VmHWM just after the "
    "method returned (interpreter, library and cloud included; `peak_increase_mib` in results.csv is "
    "the increase over the resident size before the call).",
    "- Figures from `foil_addon.core` (via `bench/metrics.py`): closed / manifold / oriented, "
    "components and genus (from the Euler characteristic, 'n/a' where the mesh is not closed) from "
    "`edge_topology`; self-intersecting face pairs from the exact `self_intersections`; **enclosed**: "
    "share of the cloud's points with generalised winding number >= 0.5 or within 1e-3 diag of the "
    "surface (on 10,000 fixed random points above that size); **on surface**: share within 1e-3 "
    "diag; Chamfer and Hausdorff distance to the true surface (analytic or model mesh), over the "
    "bounding-box diagonal; minimum angles of the triangles in degrees.",
    "- Clouds: area-uniform samples with a fixed seed (`bench/cases.py` lists every case); noise: "
    "Gaussian, sigma 0.5 % of the diagonal per coordinate. The paper's 12-point box and its 4 "
    "coplanar points are fixed point sets. d is the mean nearest-neighbour spacing.",
]


BATCH_RESULTS = os.path.join(ROOT, "bench", "results", "batch", "results.json")


def batch_section(path: str = BATCH_RESULTS) -> str:
    """The batch command's speedup on the 2k clouds (bench/batch_speedup.py writes the file)."""
    if not os.path.isfile(path):
        return "Not measured: run `.venv/bin/python bench/batch_speedup.py`."
    with open(path) as fh:
        batch = json.load(fh)
    wall = {k: f"{v:.1f}" for k, v in (batch.get("median_wall_s") or {}).items()}
    return (f"`python -m foil_addon.core batch` over the {len(batch.get('clouds') or {})} clouds of "
            f"the 2k tier, the whole command timed (cluster start included), median of the runs: "
            f"1 worker {wall.get('1', '-')} s, 2 workers {wall.get('2', '-')} s, "
            f"**{batch.get('speedup_2_over_1', 0):.2f}x** on {batch.get('cpu_count', '?')} cores "
            f"(`{batch.get('command', 'bench/batch_speedup.py')}`). The speedup is bounded by the "
            "slowest cloud and the cluster's start.")


def benchmarks_md(results, figure_rel) -> str:
    rows = results["rows"]
    mode = results.get("mode")
    out = [
        "# Benchmarks",
        "",
        f"<!-- generated by bench/report.py from bench/results/{mode}/results.json; do not edit -->",
        "",
        "The foil against established surface-reconstruction methods and against Blender's own tools, "
        "measured side by side in one run on the same clouds. Rerun it with:",
        "",
        "```sh",
        "bash bench/setup.sh            # .venv-bench with CGAL, Open3D, PyMeshLab (needs libusb-1.0-0)",
        ".venv/bin/python bench/run.py  # this document; --quick for CI's subset",
        "```",
        "",
        "## Machine and run",
        "",
        machine_block(results),
        "",
        "## Reading",
        "",
        reading(results),
        "",
        "## Summary",
        "",
        summary_md(results),
        "## Time against points",
        "",
        f"![time against points]({figure_rel})",
        "",
        "## Foil scaling",
        "",
        scaling_intro(results),
        "",
        scaling_table(results),
        "",
        "## Foil iterations",
        "",
        foil_table(rows),
        "",
        "## Batches: two Dask workers over one",
        "",
        batch_section(),
        "",
        "## How it is measured",
        "",
        *HOW_MEASURED,
        "",
        "Parameters:",
        "",
        method_text(),
        "",
        "## What this run covers",
        "",
        coverage_table(results),
        "",
        "## Failures, timeouts and skipped clouds",
        "",
        failures_list(results),
        "",
        "## The clouds side by side",
        "",
        "Per tier, one row per method; every figure of every run is in the results.csv beside "
        f"the results.json (`bench/results/{mode}/` for this report). 'ok' means closed, manifold, "
        "oriented and free of "
        "self-intersections.",
        "",
    ]
    for key in tiers_of(rows):
        out.append(tier_section(rows, key))
    return "\n".join(out).rstrip() + "\n"


def write_all(results, report_dir, publish=False) -> list[str]:
    """Write BENCHMARKS.md, summary.md and the plot; returns the paths written.

    ``publish``: ``report_dir`` is the repository, so the files go where the README expects them
    (BENCHMARKS.md at the root, bench/summary.md, bench/figures/time_vs_points.png); otherwise all
    three go inside ``report_dir``.
    """
    bench_md = os.path.join(report_dir, "BENCHMARKS.md")
    if publish:
        summary = os.path.join(report_dir, "bench", "summary.md")
        figure = os.path.join(report_dir, "bench", "figures", "time_vs_points.png")
    else:
        summary = os.path.join(report_dir, "summary.md")
        figure = os.path.join(report_dir, "figures", "time_vs_points.png")
    os.makedirs(os.path.dirname(summary), exist_ok=True)
    written = []
    note = plot_time_vs_points(results, figure)
    if note is None:
        written.append(figure)
    text = benchmarks_md(results, os.path.relpath(figure, os.path.dirname(bench_md)))
    if note:
        text = text.replace("![time against points]", f"_{note}_ ![time against points]")
    with open(bench_md, "w") as fh:
        fh.write(text)
    written.append(bench_md)
    with open(summary, "w") as fh:
        fh.write(summary_md(results))
    written.append(summary)
    return written


def console_table(results) -> str:
    """A compact plain table for the terminal and CI logs."""
    head = f"{'case':28s} {'method':14s} {'status':8s} {'time s':>8s} {'MiB':>6s} {'faces':>8s} " \
           f"{'closed':>6s} {'manif':>5s} {'selfX':>6s} {'encl%':>6s} {'chamf':>8s} {'hausd':>8s}"
    lines = [head, "-" * len(head)]
    for r in sorted(results["rows"], key=lambda r: (_case_sort_key(r), ORDER.index(r["method"])
                                                    if r["method"] in ORDER else 99)):
        m = r.get("metrics") or {}
        if r.get("status") != "ok":
            lines.append(f"{r['case']:28s} {r['method']:14s} {_status_text(r)[:90]}")
            continue
        manif = m.get("edge_manifold") and m.get("vertex_manifold") if m.get("edge_manifold") is not None else None
        lines.append(
            f"{r['case']:28s} {r['method']:14s} {'ok':8s} {_secs(r.get('time_s')):>8s} "
            f"{_num(_mib(r)):>6s} {_num(r.get('faces')):>8s} {_num(m.get('closed')):>6s} "
            f"{_num(manif):>5s} {_num(m.get('self_intersections')):>6s} "
            f"{_pct(m.get('enclosed')):>6s} {_num(m.get('chamfer')):>8s} {_num(m.get('hausdorff')):>8s}")
    for r in results.get("scaling") or []:
        e = r.get("extra") or {}
        lines.append(f"{r['case']:28s} foil           "
                     + (f"{'ok':8s} {_secs(r.get('time_s')):>8s} {_num(_mib(r)):>6s} "
                        f"verts {_num(e.get('final_vertices'))}" if r.get("status") == "ok"
                        else _status_text(r)))
    lines.append(f"total {results.get('total_s', 0):.0f} s")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="a results.json written by bench/run.py")
    ap.add_argument("--report-dir", default=None)
    args = ap.parse_args(argv)
    with open(args.results) as fh:
        results = json.load(fh)
    default = results.get("mode") == "default" and not results.get("partial")
    report_dir = os.path.abspath(args.report_dir or (ROOT if default else
                                                     os.path.dirname(os.path.abspath(args.results))))
    for p in write_all(results, report_dir, publish=(report_dir == ROOT)):
        print("wrote", p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
