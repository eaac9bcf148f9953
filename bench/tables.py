"""The tables of the benchmark's report, each a function of a results.json (bench/report.py).

Full per-run figures stay in results.csv; these tables pick what a reader compares: one row per
method, and per tier one row per method with the clouds side by side.
"""

from __future__ import annotations

import math
from statistics import median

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
    "gn_volume": "Blender Points to Volume",
    "shrinkwrap": "Blender Shrinkwrap",
    "gn_sdf": "Blender SDF grid",
}
ORDER = list(LABELS)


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
    head = ["method", "ran", "valid", "enclosed", "pieces (max)", "genus (max)",
            "Chamfer", "min-angle p5"]
    head += [f"{_size_label(n)} (s)" for n in sizes]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for method in _methods_in(rows):
        mine = [r for r in rows if r["method"] == method and r.get("status") != "not run"]
        if not mine:
            why = {r.get("reason") for r in rows if r["method"] == method}
            lines.append(f"| {_label(method)} | not run: " + "; ".join(sorted(map(str, why))).split(":")[-1].split(";")[0].strip()[:60]
                         + " |" + " |" * (len(head) - 2))
            continue
        ok = _ok_rows(mine)
        valid = [v for v in (_valid(r) for r in ok) if v is not None]

        def med(key):
            vals = [_metric(r, key) for r in ok if _metric(r, key) is not None]
            return median(vals) if vals else None

        comps = [_metric(r, "components") for r in ok if _metric(r, "components") is not None]
        genera = [_metric(r, "genus") for r in ok if _metric(r, "components") is not None]
        closed = [g for g in genera if g is not None]
        genus = "-" if not genera else (f"{median(closed):g} ({max(closed)})" if closed else "n/a")
        if closed and len(closed) < len(genera):
            genus += f"; n/a in {len(genera) - len(closed)}"
        cells = [_label(method), f"{len(ok)}/{len(mine)}",
                 f"{sum(valid)}/{len(valid)}" if valid else "-", _pct(med("enclosed")),
                 f"{median(comps):g} ({max(comps)})" if comps else "-", genus,
                 _num(med("chamfer")), _num(med("min_angle_p5"))]
        for n in sizes:
            ts = [r["time_s"] for r in ok if r.get("n") == n and r.get("time_s") is not None]
            cells.append(_secs(median(ts)) if ts else "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


TIER_NOTES = {
    "default": "The default run's budgets (`TIERS` in bench/cases.py) aim at 20 minutes on this "
               "2-core machine: every cloud and every method at 2,000 points; fewer clouds and one "
               "method per family at 20,000 (spot and Suzanne there with the foil and CGAL 4d only); "
               "the bunny with CGAL (alpha 4d), Open3D Poisson and the convex hull at 200,000 (the "
               "foil there, about 10 minutes, and its scaling series run with `--all`). Each tier "
               "may start runs until its cumulative budget has passed; a run not started in time is "
               "listed as 'not run'. A run is cut where the runs after it in its slot would lose the "
               "time they are expected to take (`bench/clock.py`). `python bench/run.py --all` runs "
               "the complete matrix (every cloud x 2k/20k/200k x clean/noisy x every method) without "
               "a budget.",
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



# -- per tier: the clouds side by side ------------------------------------------------------------------

def tiers_of(rows) -> list[tuple]:
    """(points, noise) of each group of runs, smallest first; fixed clouds join the first group."""
    keys = sorted({(r.get("n") or 0, r.get("noise") or 0.0) for r in rows if r.get("n", 0) > 100})
    return keys


def tier_rows(rows, key):
    n, noise = key
    first = key == (tiers_of(rows) or [None])[0]
    return [r for r in rows if ((r.get("n") or 0), (r.get("noise") or 0.0)) == key
            or (first and (r.get("n") or 0) <= 100)]


def _genus_cell(m):
    if m.get("components") is None:
        return "-"
    genus = m.get("genus")
    return f"{m['components']} / {'n/a' if genus is None else genus}"


def mesh_cell(row) -> str:
    """'ok' or the first defect, then components / genus ('n/a' where the mesh is not closed)."""
    if row.get("status") != "ok":
        return "not run" if row.get("status") == "not run" else "failed"
    m = row.get("metrics") or {}
    if m.get("closed") is None:
        return "no figures"
    if not m.get("faces"):
        return "empty"
    defect = ("open" if not m["closed"] else "non-manifold" if not (m.get("edge_manifold") and
              m.get("vertex_manifold")) else "unoriented" if not m.get("oriented") else
              f"{m['self_intersections']:,} self-int." if m.get("self_intersections") else "ok")
    return f"{defect}, {_genus_cell(m)}"


TIER_FIGURES = (
    ("time s", lambda r: _secs(r.get("time_s")) if r.get("status") == "ok" else "-"),
    ("mesh: defect, components / genus", mesh_cell),
    ("enclosed", lambda r: _pct(_metric(r, "enclosed"))),
    ("Chamfer / diag", lambda r: _num(_metric(r, "chamfer"), 2)),
)


def tier_table(rows, title, cell) -> str:
    """Rows: methods; columns: the tier's clouds; ``cell(row)`` fills each."""
    clouds = sorted({r["cloud"] for r in rows}, key=lambda c: (min((r.get("n") or 0) for r in rows
                                                                  if r["cloud"] == c), c))
    by = {(r["method"], r["cloud"]): r for r in rows}
    lines = [f"| {title} | " + " | ".join(clouds) + " |", "|---" * (len(clouds) + 1) + "|"]
    for method in _methods_in(rows):
        cells = [cell(by[(method, c)]) if (method, c) in by else "" for c in clouds]
        if any(x not in ("", "-") for x in cells):
            lines.append(f"| {_label(method)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def tier_section(rows, key) -> str:
    n, noise = key
    mine = tier_rows(rows, key)
    head = f"### {_num(n)} points, " + (f"noise {100 * noise:.1f}% diag" if noise else "clean")
    parts = [head, ""]
    for title, cell in TIER_FIGURES:
        parts += [tier_table(mine, title, cell), ""]
    return "\n".join(parts)
