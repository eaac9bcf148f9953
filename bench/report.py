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
import sys
from statistics import median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

LABELS = {
    "foil": "Foil",
    "cgal_wrap_2x": "CGAL alpha wrap 2d",
    "cgal_wrap_4x": "CGAL alpha wrap 4d",
    "o3d_poisson": "Open3D Poisson",
    "o3d_bpa": "Open3D ball pivoting",
    "o3d_alpha": "Open3D alpha shape",
    "pml_poisson": "PyMeshLab Poisson",
    "pml_bpa": "PyMeshLab ball pivoting",
    "hull": "Convex hull",
}
ORDER = list(LABELS)
PLACEHOLDER = "<!-- LEAD: reading to be written from the real figures -->"


# -- formatting -----------------------------------------------------------------------------------------

def _num(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if x == 0:
            return "0"
        if abs(x) >= 1000:
            return f"{x:,.0f}"
        if abs(x) >= 0.01:
            return f"{x:.{digits}g}" if abs(x) < 100 else f"{x:.0f}"
        return f"{x:.2e}"
    return str(x)


def _pct(x):
    return "-" if x is None else f"{100 * x:.1f}%"


def _yn(x):
    return "-" if x is None else ("yes" if x else "**no**")


def _secs(x):
    if x is None:
        return "-"
    return f"{x:.3f}" if x < 1 else (f"{x:.2f}" if x < 100 else f"{x:.0f}")


def _mib(row):
    kib = row.get("peak_kib")
    return None if not kib else kib / 1024


def _mem_cell(row):
    """'peak (+increase during the call)' in MiB."""
    peak = _mib(row)
    inc = row.get("peak_increase_kib")
    if peak is None:
        return "-"
    return f"{peak:.0f} (+{inc / 1024:.0f})" if inc is not None else f"{peak:.0f}"


def _label(method):
    return LABELS.get(method, method)


def _metric(row, key):
    m = row.get("metrics") or {}
    return m.get(key)


def _status_text(row):
    st = row.get("status")
    if st == "ok":
        return None
    reason = row.get("reason") or "unknown"
    if st == "not run":
        return reason
    return "failed: " + reason.replace("|", "/")


def _ok_rows(rows, method=None):
    return [r for r in rows if r.get("status") == "ok" and (method is None or r["method"] == method)]


def _valid(row):
    m = row.get("metrics") or {}
    need = ("closed", "edge_manifold", "vertex_manifold", "oriented")
    if any(m.get(k) is None for k in need):
        return None
    return all(m.get(k) for k in need) and (m.get("self_intersections") == 0) and m.get("faces", 0) > 0


def _methods_in(rows):
    seen = {r["method"] for r in rows}
    return [m for m in ORDER if m in seen] + sorted(seen - set(ORDER))


def _size_label(n):
    if n is None:
        return "fixed"
    return f"{n // 1000}k" if n >= 1000 and n % 1000 == 0 else str(n)


def _case_sort_key(row):
    return (row.get("n") or 0, row.get("noise") or 0, row.get("cloud") or "")


# -- tables ---------------------------------------------------------------------------------------------

DETAIL_HEAD = ("| method | time s | peak MiB (+call) | faces | closed | edge-mf | vertex-mf | oriented | comp. | genus "
               "| self-int. | enclosed | on surface | pt-dist max | pt-dist mean | Chamfer | Hausdorff "
               "| min angle min / p5 / mean |")


def detail_table(rows) -> str:
    lines = [DETAIL_HEAD, "|" + "---|" * 18]
    for r in sorted(rows, key=lambda r: ORDER.index(r["method"]) if r["method"] in ORDER else 99):
        bad = _status_text(r)
        if bad:
            lines.append(f"| {_label(r['method'])} | {bad} |" + " |" * 16)
            continue
        m = r.get("metrics") or {}
        ang = " / ".join(_num(m.get(k), 3) for k in ("min_angle_min", "min_angle_p5", "min_angle_mean"))
        cells = [
            _label(r["method"]), _secs(r.get("time_s")), _mem_cell(r), _num(r.get("faces")),
            _yn(m.get("closed")), _yn(m.get("edge_manifold")), _yn(m.get("vertex_manifold")),
            _yn(m.get("oriented")), _num(m.get("components")), _num(m.get("genus")),
            _num(m.get("self_intersections")), _pct(m.get("enclosed")), _pct(m.get("on_surface")),
            _num(m.get("point_dist_max")), _num(m.get("point_dist_mean")), _num(m.get("chamfer")),
            _num(m.get("hausdorff")), ang,
        ]
        lines.append("| " + " | ".join(cells) + " |")
        notes = [v for k, v in m.items() if k.endswith("_error")]
        ms = r.get("metrics_status")
        if ms and ms != "ok":
            notes.append(ms)
        if notes:
            lines.append(f"| ↳ {_label(r['method'])} figures | " + "; ".join(sorted(set(notes)))[:300]
                         + " |" + " |" * 16)
    return "\n".join(lines)


def foil_table(rows) -> str:
    foil = sorted([r for r in rows if r["method"] == "foil"], key=_case_sort_key)
    if not foil:
        return "_The foil did not run._"
    lines = ["| cloud | points | noise | status | time s | iterations | ms / iteration | converged | "
             "final vertices | fixed vertices |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in foil:
        e = r.get("extra") or {}
        spi = e.get("s_per_iteration")
        lines.append("| " + " | ".join([
            r["cloud"], _num(r.get("n")), _pct(r.get("noise")) if r.get("noise") else "0",
            "ok" if r.get("status") == "ok" else _status_text(r), _secs(r.get("time_s")),
            _num(e.get("iterations")), _num(spi * 1000 if spi else None),
            _num(e.get("converged")), _num(e.get("final_vertices")), _num(e.get("fixed_vertices")),
        ]) + " |")
    return "\n".join(lines)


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
        text += (f" This run did not include the series: the figures are from a separate run at "
                 f"commit {separate.get('machine', {}).get('commit', '?')} (`{SCALING_COMMAND}`, "
                 f"{separate.get('total_s', 0):.0f} s).")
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


def ratio_lines(results) -> list[str]:
    rows = results["rows"]
    out = []
    for method, base, n in results.get("ratios") or []:
        pairs = {}
        for r in _ok_rows(rows):
            if r.get("n") != n or r["method"] not in (method, base):
                continue
            pairs.setdefault(r["case"], {})[r["method"]] = r.get("time_s")
        ratios = [p[method] / p[base] for p in pairs.values()
                  if p.get(method) and p.get(base) and p[base] > 0]
        if ratios:
            gm = math.exp(sum(math.log(x) for x in ratios) / len(ratios))
            out.append(f"| {_label(method)} / {_label(base)} | {_size_label(n)} | {len(ratios)} | "
                       f"{_num(gm)} | {_num(min(ratios))} | {_num(max(ratios))} |")
        else:
            out.append(f"| {_label(method)} / {_label(base)} | {_size_label(n)} | 0 | - | - | - |")
    return out


def summary_table(results) -> str:
    """One row per method: the README's table."""
    rows = results["rows"]
    sizes = sorted({r.get("n") for r in rows if r.get("n") and r.get("cloud") not in ("paper_box", "coplanar4")})
    head = ["method", "runs ok", "closed manifold, no self-int.", "median enclosed",
            "median Chamfer / diag", "median Hausdorff / diag", "median min-angle p5"]
    head += [f"median time {_size_label(n)} (s)" for n in sizes]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for method in _methods_in(rows):
        mine = [r for r in rows if r["method"] == method and r.get("status") != "not run"]
        ok = _ok_rows(mine)
        valid = [v for v in (_valid(r) for r in ok) if v is not None]

        def med(key):
            vals = [_metric(r, key) for r in ok if _metric(r, key) is not None]
            return median(vals) if vals else None

        cells = [_label(method), f"{len(ok)}/{len(mine)}",
                 f"{sum(valid)}/{len(valid)}" if valid else "-", _pct(med("enclosed")),
                 _num(med("chamfer")), _num(med("hausdorff")), _num(med("min_angle_p5"))]
        for n in sizes:
            ts = [r["time_s"] for r in ok if r.get("n") == n and r.get("time_s") is not None]
            cells.append(_secs(median(ts)) if ts else "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


TIER_NOTES = {
    "default": "The default run's budgets (`TIERS` in bench/cases.py) aim at 20 minutes on this "
               "2-core machine, but since the finer default foil of 5c7203e runs have taken 22.5 to "
               "25 minutes (the reading gives each run's wall time): every cloud and every method at 2,000 points; fewer clouds "
               "and one method per family at 20,000 (spot and Suzanne there with the foil and CGAL "
               "4d only); the bunny with CGAL (alpha 4d), Open3D Poisson "
               "and the convex hull at 200,000 (the foil there, about 10 minutes, and its scaling "
               "series, about 7, run with `--all`). Each tier may start runs until its "
               "cumulative budget has passed; a run not started in time is listed as 'not run'. A run "
               "is cut where the runs after it in its slot would lose the time they are expected "
               "to take (twice the slot's median so far; an equal share before any has run; "
               "`bench/clock.py`). "
               "`python bench/run.py --all` runs the complete matrix (every cloud x 2k/20k/200k x "
               "clean/noisy x every method) without a budget.",
    "quick": "The quick run (CI): the foil, CGAL alpha wrapping and the convex hull on 2,000-point "
             "clouds of four shapes, and a small foil scaling series.",
    "all": "The complete matrix: every cloud x 2k/20k/200k x clean/noisy x every method, no budget.",
}


def coverage_table(results) -> str:
    rows = results["rows"] + (results.get("scaling") or [])
    budgets = results.get("budgets") or {}
    tiers = list(budgets) or sorted({r.get("tier", "-") for r in rows})
    lines = [TIER_NOTES.get(results.get("mode"), ""), "",
             "| tier | budget s | clouds | methods | runs ok | failed | not run |",
             "|---|---|---|---|---|---|---|"]
    for t in tiers:
        mine = [r for r in rows if r.get("tier") == t]
        if not mine:
            continue
        clouds = sorted({r["cloud"] for r in mine})
        methods = [_label(m) for m in _methods_in(mine)]
        b = budgets.get(t)
        lines.append(f"| {t} | {'-' if b is None else f'{b:.0f}'} | {', '.join(clouds)} | "
                     f"{', '.join(methods)} | {sum(r.get('status') == 'ok' for r in mine)} | "
                     f"{sum(r.get('status') == 'failed' for r in mine)} | "
                     f"{sum(r.get('status') == 'not run' for r in mine)} |")
    mb = results.get("metrics_budget_s")
    measured = sum(1 for r in results["rows"] if r.get("metrics_status") == "ok")
    lines += ["", f"Figures measured for {measured} of "
              f"{sum(r.get('status') == 'ok' for r in results['rows'])} meshes"
              + (f" (budget {mb:.0f} s, two at a time)." if mb else ".")]
    return "\n".join(lines)


def failures_list(results) -> str:
    bad = [r for r in results["rows"] if r.get("status") != "ok"]
    lines = []
    for r in sorted(bad, key=_case_sort_key):
        lines.append(f"- {r['case']}, {_label(r['method'])}: {_status_text(r)}")
    for s in results.get("skipped") or []:
        lines.append(f"- {s['case']}: {s['reason']}")
    return "\n".join(lines) if lines else "None."


# -- plot -----------------------------------------------------------------------------------------------

def plot_time_vs_points(results, path) -> str | None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as exc:  # noqa: BLE001
        return f"plot not drawn: matplotlib unavailable ({exc})"
    rows = [r for r in _ok_rows(results["rows"]) if r.get("n") and r.get("n", 0) >= 1000]
    fig, ax = plt.subplots(figsize=(7.5, 5))
    markers = "os^vD<>px*h"
    for i, method in enumerate(_methods_in(rows)):
        by_n = {}
        for r in rows:
            if r["method"] == method and r.get("time_s"):
                by_n.setdefault(r["n"], []).append(r["time_s"])
        if not by_n:
            continue
        ns = sorted(by_n)
        med = [median(by_n[n]) for n in ns]
        lo = [min(by_n[n]) for n in ns]
        hi = [max(by_n[n]) for n in ns]
        line, = ax.plot(ns, med, marker=markers[i % len(markers)], label=_label(method),
                        lw=2.2 if method == "foil" else 1.2)
        ax.fill_between(ns, lo, hi, color=line.get_color(), alpha=0.12)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("points in the cloud")
    ax.set_ylabel("wall time of the method (s), median over clouds; band: min-max")
    threads = (results.get("settings") or {}).get("threads", 1)
    ax.set_title(f"Time against points ({results.get('mode')} run, {results['machine'].get('cores')} "
                 f"cores, {threads} thread(s) per method)")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no successful run", transform=ax.transAxes, ha="center")
    fig.tight_layout()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return None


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
        f"- Orchestrator: Python {m.get('python')}; repository commit {m.get('commit')}; "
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
        f"Measured in one run on the same clouds ({m.get('cpu', 'unknown CPU')}, {m.get('cores')} cores), "
        f"each method in its own process on {(results.get('settings') or {}).get('threads', 1)} thread(s); "
        "medians over the runs that finished ('runs ok' counts those that failed or timed out); "
        "distances over the bounding-box diagonal; 'closed manifold' also requires oriented faces "
        "and no self-intersection. Details: BENCHMARKS.md.",
    ]
    if ratio:
        parts += ["", "| speed ratio | points | clouds | geometric mean | min | max |",
                  "|---|---|---|---|---|---|", *ratio]
    return "\n".join(parts) + "\n"


def benchmarks_md(results, figure_rel) -> str:
    rows = results["rows"]
    mode = results.get("mode")
    out = [
        "# Benchmarks",
        "",
        f"<!-- generated by bench/report.py from bench/results/{mode}/results.json; do not edit by hand "
        "except the reading -->",
        "",
        "The foil against established surface-reconstruction methods, measured side by side in one run "
        "on the same clouds. Rerun it with:",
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
        PLACEHOLDER,
        "",
        "> **Placeholder for the lead.** Where the foil wins, where it loses and why, written from the "
        "figures below once a full run on the final foil exists. Replace this paragraph (report.py "
        "keeps whatever stands between the two markers when it regenerates this file).",
        "",
        PLACEHOLDER,
        "",
        "## Summary",
        "",
        summary_md(results),
        "## Time against points",
        "",
        f"![time against points]({figure_rel})",
        "",
        "## Speed against a baseline measured in the same run",
        "",
        "Ratios of the method's wall time over the baseline's on the same clouds (below 1: faster).",
        "",
        "| speed ratio | points | clouds | geometric mean | min | max |",
        "|---|---|---|---|---|---|",
        *ratio_lines(results),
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
        "## How it is measured",
        "",
        "- Each method runs in its own worker process (`bench/worker.py`), one at a time, the figures "
        "of all meshes afterwards (untimed). **Time** is the library call "
        "itself (normal estimation included where the method needs normals; conversion to and from the "
        "library's own types excluded and saved as `convert_s` in results.csv); **peak MiB** is the "
        "worker's VmHWM just after the method returned (it includes the Python interpreter, the "
        "imported library and the cloud; the increase over the resident size before the call is "
        "`peak_increase_mib` in results.csv).",
        "- Figures from `foil_addon.core` (via `bench/metrics.py`): closed / manifold / oriented, "
        "components and genus from `edge_topology`; self-intersecting face pairs from the exact "
        "`self_intersections`; **enclosed**: share of the cloud's points with generalised winding "
        "number >= 0.5 or within 1e-3 diag of the surface (estimated on 10,000 fixed random points "
        "above that size); **on surface**: share within 1e-3 diag; point-to-surface distances, "
        "Chamfer and Hausdorff distance to the TRUE surface (analytic mesh or model mesh), all over "
        "the bounding-box diagonal; minimum angles of the triangles in degrees.",
        "- Clouds: area-uniform samples with a fixed seed (`bench/cases.py`, which lists every case); "
        "noise: Gaussian, sigma 0.5 % of the diagonal per coordinate. The paper's 12-point box and its "
        "4 coplanar points are fixed point sets.",
        "- Parameters: CGAL alpha = 2d and 4d (d = mean nearest-neighbour spacing), offset = alpha/30; "
        "Open3D normals from 30 neighbours oriented over a 10-NN tangent-plane graph, Poisson depth 8 "
        "untrimmed, ball pivoting radii d, 2d, 4d, alpha shape alpha = 0.1 diag; PyMeshLab normals "
        "from 10 neighbours, Poisson depth 8, ball pivoting radius 2d; both libraries' normals are "
        "signed outward by the divergence test (mean of (p - c) . n > 0). The foil uses default "
        "`FoilParams`.",
        "",
        "## What this run covers",
        "",
        coverage_table(results),
        "",
        "## Failures, timeouts and skipped clouds",
        "",
        failures_list(results),
        "",
        "## Every run",
        "",
    ]
    by_case = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    for case in sorted(by_case, key=lambda c: _case_sort_key(by_case[c][0])):
        r0 = by_case[case][0]
        info = (results.get("clouds") or {}).get(case, {})
        noise = f", noise {100 * r0['noise']:.1f}% diag" if r0.get("noise") else ", clean"
        out += [f"### {r0['cloud']}, {_num(r0.get('n'))} points{noise}", ""]
        if info.get("spacing"):
            out += [f"Mean spacing {_num(info['spacing'] / info['diag'])} diag; true surface "
                    f"{_num(info.get('true_faces'))} faces.", ""]
        out += [detail_table(by_case[case]), ""]
    return "\n".join(out) + "\n"


def _keep_reading(new_text, old_path):
    """Carry over the lead's reading (between the two PLACEHOLDER markers) from the old file."""
    if not os.path.exists(old_path):
        return new_text
    with open(old_path) as fh:
        old = fh.read()
    if old.count(PLACEHOLDER) < 2 or new_text.count(PLACEHOLDER) < 2:
        return new_text
    o1 = old.index(PLACEHOLDER)
    o2 = old.index(PLACEHOLDER, o1 + 1)
    n1 = new_text.index(PLACEHOLDER)
    n2 = new_text.index(PLACEHOLDER, n1 + 1)
    return new_text[:n1] + old[o1:o2] + new_text[n2:]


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
        text = text.replace(f"![time against points]", f"_{note}_ ![time against points]")
    text = _keep_reading(text, bench_md)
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
    default = results.get("mode") == "default"
    report_dir = os.path.abspath(args.report_dir or (ROOT if default else
                                                     os.path.dirname(os.path.abspath(args.results))))
    for p in write_all(results, report_dir, publish=(report_dir == ROOT)):
        print("wrote", p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
