"""Run the Foil benchmark: every method side by side on the same clouds, in one run.

    bash bench/setup.sh                      # once: .venv-bench with the peers (--quick: CGAL only)
    .venv/bin/python bench/run.py            # the default comparison, under 20 min on 2 cores
    .venv/bin/python bench/run.py --quick    # CI's subset, under 3 min
    .venv/bin/python bench/run.py --all      # the complete matrix, no budget (hours)
    .venv/bin/python bench/run.py --methods gn_volume,shrinkwrap,gn_sdf --tiers 20k-blender
                                             # Blender's tools on the 20k bunny (--project-python)

What it does: builds the clouds listed in bench/cases.py (fixed seed) with foil_testkit.clouds;
times each method on each cloud in its own worker process (bench/worker.py, run with the peers' Python
from .venv-bench, or for Blender's tools the project's Python with bpy: its peak memory is its own, a
crash or a missing package is one row), one at a time
and within the budgets of bench/cases.py; then measures every mesh (bench/metrics.py, on
foil_addon.core.geometry.quality), two at a time; then the foil's scaling series. It writes OUT/results.json and
OUT/results.csv, then the report (bench/report.py): BENCHMARKS.md, bench/summary.md and
bench/figures/time_vs_points.png for the default run; the same three files inside OUT for --quick and
--all, so CI never rewrites the committed ones.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

import cases as cases_mod  # noqa: E402  (bench/cases.py)
from clock import Clock  # noqa: E402
from measuring import MetricsServers  # noqa: E402
from machine import machine_info  # noqa: E402
from methods import METHODS  # noqa: E402
from results_csv import write_csv  # noqa: E402
from sampling import make_cloud  # noqa: E402

DEFAULT_VENV = os.path.join(ROOT, ".venv-bench")


def log(msg: str) -> None:
    print(msg, flush=True)


# -- one method on one cloud ----------------------------------------------------------------------------

def thread_env(threads: int) -> dict:
    """Environment that holds OpenMP, OpenBLAS and MKL to ``threads`` threads, and imports the
    core from this tree (whichever checkout the peers' venv has installed)."""
    n = str(threads)
    return dict(os.environ, PYTHONUNBUFFERED="1", OMP_NUM_THREADS=n, OPENBLAS_NUM_THREADS=n,
                MKL_NUM_THREADS=n, NUMEXPR_NUM_THREADS=n, PYTHONPATH=ROOT)


def _run_logged(cmd, log_path, env, timeout):
    """Run ``cmd`` in its own session, output to ``log_path``; kill its group on timeout.

    Returns the finished process and whether it timed out.
    """
    with open(log_path, "wb") as logf:
        proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True, cwd=ROOT)
        try:
            proc.wait(timeout=timeout)
            return proc, False
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return proc, True


def run_worker(python, method, cloud_path, out_prefix, timeout, target_vertices=None,
               metrics=True, threads=1, nominal_timeout=None) -> dict:
    cmd = [python, os.path.join(HERE, "worker.py"), "--method", method, "--cloud", cloud_path,
           "--out", out_prefix, "--threads", str(threads)]
    if target_vertices:
        cmd += ["--target-vertices", str(target_vertices)]
    if not metrics:
        cmd.append("--no-metrics")
    json_path = out_prefix + ".json"
    if os.path.exists(json_path):
        os.unlink(json_path)
    env = thread_env(threads)
    t0 = time.perf_counter()
    proc, timed_out = _run_logged(cmd, out_prefix + ".log", env, timeout)
    elapsed = time.perf_counter() - t0
    rec = {}
    if os.path.exists(json_path):
        with open(json_path) as fh:
            rec = json.load(fh)
    rec.setdefault("method", method)
    rec["process_s"] = elapsed
    rec["returncode"] = proc.returncode
    status = rec.get("status")
    if timed_out:
        if status == "ok":  # the method finished, the measurements did not
            rec["metrics_status"] = f"timeout: metrics unfinished after {timeout:.0f} s in all"
        else:
            rec["status"] = "failed"
            rec["reason"] = f"timeout after {timeout:.0f} s"
            if nominal_timeout and timeout < nominal_timeout - 0.5:
                rec["reason"] += (f" (cut from {nominal_timeout:.0f} s to leave the later runs of its "
                                  "budget slot their share)")
    elif status not in ("ok", "failed", "not run"):
        rec["status"] = "failed"
        tail = ""
        try:
            with open(out_prefix + ".log", "rb") as fh:
                tail = fh.read()[-400:].decode("utf-8", "replace").strip().splitlines()[-1:]
                tail = tail[0] if tail else ""
        except OSError:
            pass
        sig = -proc.returncode if proc.returncode and proc.returncode < 0 else None
        how = f"crashed (signal {signal.Signals(sig).name})" if sig else f"exited {proc.returncode}"
        rec["reason"] = f"{how} {('- ' + tail) if tail else ''}".strip()[:300]
    elif status == "ok" and rec.get("metrics_status") == "running":
        sig = -proc.returncode if proc.returncode and proc.returncode < 0 else None
        rec["metrics_status"] = f"crashed during metrics ({signal.Signals(sig).name if sig else proc.returncode})"
    rec.pop("traceback", None)
    return rec


# -- main -----------------------------------------------------------------------------------------------

def _report_dir(results, out, explicit=None) -> str:
    if explicit:
        return os.path.abspath(explicit)
    same = os.path.abspath(out) == os.path.abspath(os.path.join(HERE, "results", "default"))
    return ROOT if results.get("mode") == "default" and same and not results.get("partial") else out


def resume_figures(args) -> int:
    """--resume-figures OUT: complete the figures of a finished run (untimed; no method reruns)."""
    out = os.path.abspath(args.resume_figures)
    with open(os.path.join(out, "results.json")) as fh:
        results = json.load(fh)
    python = args.python or results["machine"].get("worker_python") or sys.executable
    todo = [r for r in results["rows"] if r.get("status") == "ok" and r.get("metrics_status") != "ok"]
    log(f"resume figures: {len(todo)} meshes of {out}")

    def one(r):
        prefix = os.path.join(out, "runs", f"{r['case']}--{r['method']}")
        cloud = os.path.join(out, "clouds", f"{r['case']}.npz")
        if not (os.path.exists(prefix + ".mesh.npz") and os.path.exists(cloud)):
            return r, {"metrics_status": r.get("metrics_status")}
        m = servers.measure(cloud, prefix, cases_mod.timeout(r.get("n"), "all") * 2)
        m["metrics_note"] = "figures measured afterwards by --resume-figures"
        return r, m

    from concurrent.futures import ThreadPoolExecutor

    with MetricsServers(python, thread_env(1), os.path.join(out, "runs")) as servers, \
            ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for r, m in pool.map(one, todo):
            r.update(m)
            log(f"  {r['case']:28s} {r['method']:14s} figures: {r.get('metrics_status')}")
    results["resumed_figures"] = len(todo)
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump(results, fh, indent=1, default=str)
    write_csv(os.path.join(out, "results.csv"), results["rows"] + results.get("scaling", []))
    import report  # bench/report.py

    report_dir = _report_dir(results, out, args.report_dir)
    for p in report.write_all(results, report_dir, publish=(report_dir == ROOT)):
        log(f"wrote {p}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Foil benchmark: every method on the same clouds.")
    mode_group = ap.add_mutually_exclusive_group()
    mode_group.add_argument("--quick", action="store_true",
                            help="CI subset: foil, CGAL alpha wrap, convex hull on 2,000-point clouds")
    mode_group.add_argument("--all", action="store_true",
                            help="the complete matrix (every cloud, size, noise and method), no budget")
    ap.add_argument("--out", default=None,
                    help="results folder (default bench/results/<mode>)")
    ap.add_argument("--report-dir", default=None,
                    help="where BENCHMARKS.md, summary.md and figures/ go (default: the repository "
                         "for the default run, OUT for --quick and --all)")
    ap.add_argument("--python", default=None,
                    help="interpreter for the workers (default .venv-bench/bin/python if present)")
    ap.add_argument("--project-python", default=None,
                    help="interpreter for Blender's tools, with bpy (default: the one running this)")
    ap.add_argument("--methods", default=None, help="comma-separated subset of methods")
    ap.add_argument("--clouds", default=None, help="comma-separated subset of clouds")
    ap.add_argument("--tiers", default=None,
                    help="comma-separated subset of the default run's tiers (e.g. 2k,20k)")
    ap.add_argument("--no-scaling", action="store_true")
    ap.add_argument("--threads", type=int, default=1,
                    help="threads each method may use (OpenMP/BLAS and the libraries' own settings); "
                         "default 1, so that no method's figure depends on how it parallelises")
    ap.add_argument("--jobs", type=int, default=2, help="meshes measured at once (untimed phase)")
    ap.add_argument("--resume-figures", metavar="OUT", default=None,
                    help="measure the meshes of a finished run (OUT/results.json) whose figures are "
                         "missing, without rerunning or retiming any method, then rewrite its report")
    args = ap.parse_args(argv)
    if args.resume_figures:
        return resume_figures(args)
    import report  # bench/report.py

    mode = "quick" if args.quick else ("all" if args.all else "default")
    out = os.path.abspath(args.out or os.path.join(HERE, "results", mode))
    partial = bool(args.methods or args.clouds or args.tiers or args.no_scaling)
    # Only a complete default run rewrites the committed BENCHMARKS.md and bench/summary.md.
    report_dir = os.path.abspath(args.report_dir or (ROOT if mode == "default" and not partial else out))
    python = args.python or (os.path.join(DEFAULT_VENV, "bin", "python")
                             if os.path.exists(os.path.join(DEFAULT_VENV, "bin", "python"))
                             else sys.executable)
    project_python = args.project_python or sys.executable
    pythons = {"peers": python, "project": project_python}
    os.makedirs(os.path.join(out, "clouds"), exist_ok=True)
    os.makedirs(os.path.join(out, "runs"), exist_ok=True)

    command = "python bench/run.py" + "".join(" " + shlex.quote(a) for a in
                                              (sys.argv[1:] if argv is None else argv))
    clock = Clock(cases_mod.tier_budgets(mode))
    log(f"foil bench: {mode} run, workers on {python}, results in {out}")
    machine = machine_info(python, project_python)

    selected_methods = set(args.methods.split(",")) if args.methods else None
    selected_clouds = set(args.clouds.split(",")) if args.clouds else None
    selected_tiers = set(args.tiers.split(",")) if args.tiers else None
    all_cases = [c for c in cases_mod.build(mode)
                 if (selected_clouds is None or c.cloud.name in selected_clouds)
                 and (selected_tiers is None or c.tier.split("/")[0] in selected_tiers)]

    rows: list[dict] = []
    unavailable: dict = {}   # method -> why, once a worker has said it does not exist here
    to_measure: list[tuple] = []
    skipped: list[dict] = []
    cloud_info: dict = {}

    def cloud_file(spec, n, noise):
        key = cases_mod.Case(spec, n, noise, ()).key
        path = os.path.join(out, "clouds", key + ".npz")
        if key in cloud_info:
            return path, cloud_info[key]
        try:
            t0 = time.perf_counter()
            data = make_cloud(spec, n, noise, cases_mod.SEED)
            np.savez(path, **data)
            cloud_info[key] = {"n": int(data["n"]), "spacing": data["spacing"], "diag": data["diag"],
                               "true_faces": int(len(data["true_faces"])),
                               "make_s": time.perf_counter() - t0}
        except Exception as exc:  # noqa: BLE001
            reason = str(exc) if str(exc).startswith("skipped") else \
                f"cloud failed: {type(exc).__name__}: {exc}"
            cloud_info[key] = {"error": reason[:300]}
            log(f"  {key}: {reason}")
        return path, cloud_info[key]

    def not_run(tier):
        return f"not run: the time budget of slot '{tier}' was used up (bench/cases.py)"

    # Runs still to come in each budget slot (for the fair-share time limits).
    slot_runs: dict = {}
    for case in all_cases:
        n_m = sum(1 for m in case.methods if selected_methods is None or m in selected_methods)
        slot_runs[case.tier] = slot_runs.get(case.tier, 0) + n_m

    # Phase 1: every method on every cloud, one at a time (timed). A run's worker starts only once
    # the one before has ended: starting it during that run, to hide its import (process starts
    # and imports are about 110 s of the default run), made the peers' 2k runs up to a fifth
    # slower (Open3D's Poisson, same hour, alternating: 5.3 and 5.0 s against 4.3 and 4.3 s on six
    # clouds; tried and reverted).
    for case in all_cases:
        path, info = cloud_file(case.cloud, case.n, case.noise)
        base = {"case": case.key, "cloud": case.cloud.name, "n": info.get("n", case.n),
                "noise": case.noise, "tier": case.tier}
        if "error" in info:
            if not any(s["case"] == case.key for s in skipped):
                skipped.append({**base, "reason": info["error"]})
            continue
        for method in case.methods:
            if selected_methods is not None and method not in selected_methods:
                continue
            runs_left = slot_runs.get(case.tier, 1)
            slot_runs[case.tier] = runs_left - 1
            if method in unavailable:
                rows.append({**base, "method": method, "status": "not run", "reason": unavailable[method]})
                continue
            if not clock.can_start(case.tier):
                rows.append({**base, "method": method, "status": "not run", "reason": not_run(case.tier)})
                continue
            prefix = os.path.join(out, "runs", f"{case.key}--{method}")
            limit = cases_mod.timeout(case.n, mode)
            started = clock.elapsed()
            runtime = METHODS[method].runtime if method in METHODS else "peers"
            rec = run_worker(pythons[runtime], method, path, prefix,
                             clock.limit(limit, case.tier, runs_left),
                             metrics=False,
                             threads=args.threads, nominal_timeout=limit)
            clock.took(case.tier, clock.elapsed() - started)
            rec.update(base)
            rows.append(rec)
            if rec.get("status") == "not run" and str(rec.get("reason")).startswith("unavailable"):
                unavailable[method] = rec["reason"]
            if rec.get("status") == "ok":
                to_measure.append((rec, method, path, prefix, limit))
            what = (f"{rec.get('time_s', 0):8.2f} s  {rec.get('faces', '-')} faces"
                    if rec.get("status") == "ok" else rec.get("reason", "?"))
            log(f"  {case.key:28s} {method:14s} {what}")

    # The foil's scaling series (timed, no figures).
    scaling_rows: list[dict] = []
    sc = cases_mod.scaling(mode)
    if not args.no_scaling and (selected_methods is None or "foil" in selected_methods):
        spec = cases_mod.scaling_cloud(mode)
        skip = mode == "default" and not sc.get("in_default", True)
        path, info = (None, {}) if skip else cloud_file(spec, sc["n"], 0.0)
        for i, target in enumerate(sc["targets"]):
            base = {"case": f"scaling-{target}", "cloud": spec.name, "n": info.get("n", sc["n"]),
                    "noise": 0.0, "target_vertices": target, "tier": "scaling", "method": "foil"}
            if skip:
                scaling_rows.append({**base, "status": "not run", "reason": (
                    "not in the default run: the series takes about 7 min here and runs on its "
                    "own with " + report.SCALING_COMMAND)})
                continue
            if "error" in info:
                scaling_rows.append({**base, "status": "failed", "reason": info["error"]})
                continue
            if not clock.can_start("scaling"):
                scaling_rows.append({**base, "status": "not run", "reason": not_run("scaling")})
                continue
            prefix = os.path.join(out, "runs", f"scaling-{target}--foil")
            limit = cases_mod.QUICK["timeout"] if mode == "quick" else cases_mod.SCALING_TIMEOUT
            rec = run_worker(python, "foil", path, prefix,
                             clock.limit(limit, "scaling", len(sc["targets"]) - i), target_vertices=target,
                             metrics=False, threads=args.threads, nominal_timeout=limit)
            rec.update(base)
            scaling_rows.append(rec)
            log(f"  scaling target {target:7d}: "
                + (f"{rec.get('time_s', 0):.2f} s, {rec.get('vertices')} vertices"
                   if rec.get("status") == "ok" else rec.get("reason", "?")))

    # Phase 2: the figures of every mesh, `--jobs` at a time (untimed, so they may share the cores).
    methods_done = clock.elapsed()
    metrics_budget = cases_mod.metrics_budget(mode)
    log(f"methods done in {methods_done:.0f} s; measuring {len(to_measure)} meshes, {args.jobs} at a time")
    t_metrics = time.perf_counter()

    def measure(item):
        rec, method, path, prefix, limit = item
        left = None if metrics_budget is None else metrics_budget - (time.perf_counter() - t_metrics)
        if left is not None and left <= 0:
            return rec, {"metrics_status": f"not measured: the figures' budget of {metrics_budget:.0f} s "
                                           "was used up"}
        return rec, servers.measure(path, prefix,
                                    limit if left is None else min(limit, max(left, 10)))

    from concurrent.futures import ThreadPoolExecutor

    # Largest clouds first: their figures are the costliest and the budget must not starve them.
    to_measure.sort(key=lambda item: -(item[0].get("n") or 0))
    with MetricsServers(python, thread_env(1), os.path.join(out, "runs")) as servers, \
            ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for rec, mrec in pool.map(measure, to_measure):
            rec.update(mrec)
            st = rec.get("metrics_status")
            if st != "ok":
                log(f"  {rec['case']:28s} {rec['method']:14s} figures: {st}")
    total = clock.elapsed()
    log(f"figures done in {time.perf_counter() - t_metrics:.0f} s")

    results = {"mode": mode, "command": command, "machine": machine,
               "total_s": total, "methods_s": methods_done, "budgets": cases_mod.tier_budgets(mode),
               "metrics_budget_s": metrics_budget, "rows": rows, "skipped": skipped,
               "scaling": scaling_rows, "clouds": cloud_info,
               "ratios": cases_mod.RATIOS_QUICK if mode == "quick" else cases_mod.RATIOS,
               "partial": partial,
               "settings": {"surface_tol": "1e-3 diag", "seed": cases_mod.SEED, "threads": args.threads}}
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump(results, fh, indent=1, default=str)
    write_csv(os.path.join(out, "results.csv"), rows + scaling_rows)
    log(f"results: {os.path.join(out, 'results.json')} ({total:.0f} s)")

    for p in report.write_all(results, report_dir, publish=(report_dir == ROOT)):
        log(f"wrote {p}")
    print(report.console_table(results), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
