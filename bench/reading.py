"""The short reading at the top of BENCHMARKS.md, computed from the run's results (never hand-written:
older runs live in git). Each sentence is a figure of this run; one whose figures are missing is
left out (tests/bench/test_report.py)."""

from __future__ import annotations

import math
from statistics import median

from tables import _label, _methods_in, _metric, _num, _ok_rows, _pct, _size_label, _valid

BLENDER = ("gn_volume", "shrinkwrap", "gn_sdf")


def _names(items) -> str:
    items = list(items)
    return ", ".join(items[:-1]) + (" and " if len(items) > 1 else "") + items[-1] if items else ""


def _span(values, fmt=lambda v: f"{v:,}") -> str:
    lo, hi = min(values), max(values)
    return fmt(lo) if lo == hi else f"{fmt(lo)} to {fmt(hi)}"


def _coverage(results) -> str:
    rows = results["rows"]
    count = {s: sum(r.get("status") == s for r in rows) for s in ("ok", "failed", "not run")}
    return (f"This run ({results.get('mode')}) "
            f"finished {count['ok']} of {len(rows)} runs ({count['failed']} failed, "
            f"{count['not run']} not run) in {results.get('total_s', 0):.0f} s, "
            f"{results.get('methods_s', 0):.0f} s of them timed.")


def _validity(rows) -> str:
    every, some, none = [], [], []
    for method in _methods_in(rows):
        judged = [v for v in (_valid(r) for r in _ok_rows(rows, method)) if v is not None]
        if not judged:
            continue
        good = sum(judged)
        name = f"{_label(method)} ({good}/{len(judged)})"
        (every if good == len(judged) else some if good else none).append(name)
    parts = []
    if every:
        parts.append(f"closed, manifold, oriented and free of self-intersections in every run: "
                     f"{_names(every)}")
    if some:
        parts.append(f"in some: {_names(some)}")
    if none:
        parts.append(f"in none: {_names(none)}")
    return ("Meshes " + "; ".join(parts) + ".") if parts else ""


def _enclosing(rows) -> str:
    full = [_label(m) for m in _methods_in(rows)
            if (vals := [_metric(r, "enclosed") for r in _ok_rows(rows, m)
                         if _metric(r, "enclosed") is not None]) and min(vals) >= 0.999]
    return f"Every point enclosed in every run: {_names(full)}." if full else ""


def _speed(results) -> str:
    method, base, n = (results.get("ratios") or [(None, None, None)])[0]
    if method is None:
        return ""
    pairs = {}
    for r in _ok_rows(results["rows"]):
        if r.get("n") == n and r["method"] in (method, base) and r.get("time_s"):
            pairs.setdefault(r["case"], {})[r["method"]] = r["time_s"]
    ratios = [p[method] / p[base] for p in pairs.values() if len(p) == 2]
    if not ratios:
        return ""
    gm = math.exp(sum(map(math.log, ratios)) / len(ratios))
    return (f"At {_size_label(n)} points {_label(method)} takes {_num(gm)} times the time of "
            f"{_label(base)} (geometric mean over {len(ratios)} clouds, {_num(min(ratios))} to "
            f"{_num(max(ratios))}).")


def _valid_medians(rows, key, n=None) -> dict:
    """Each method's median ``key`` over its valid meshes (of ``n`` points, if given)."""
    meds = {}
    for m in _methods_in(rows):
        vals = [_metric(r, key) for r in _ok_rows(rows, m)
                if (n is None or r.get("n") == n) and _valid(r) and _metric(r, key) is not None]
        if vals:
            meds[m] = median(vals)
    return meds


def _accuracy(rows, n) -> str:
    meds = _valid_medians(rows, "chamfer", n)
    if "foil" not in meds or len(meds) < 2:
        return ""
    best = min((m for m in meds if m != "foil"), key=meds.get)
    return (f"Median Chamfer distance / diag over the valid meshes at {_size_label(n)}: "
            f"{_label('foil')} {_num(meds['foil'])}, the closest valid peer {_label(best)} "
            f"{_num(meds[best])}.")


def _angles(rows) -> str:
    meds = _valid_medians(rows, "min_angle_p5")
    if "foil" not in meds or len(meds) < 2:
        return ""
    best = max((m for m in meds if m != "foil"), key=meds.get)
    return (f"Triangle shape (median 5th-percentile smallest angle, valid meshes): "
            f"{_label('foil')} {_num(meds['foil'])} degrees, the best valid peer {_label(best)} "
            f"{_num(meds[best])}.")


def _blender(rows) -> str:
    out = []
    for method in BLENDER:
        mine = [r for r in rows if r["method"] == method]
        ok = [r for r in _ok_rows(mine) if _metric(r, "components") is not None]
        if not mine:
            continue
        if not ok:
            reasons = {str(r.get("reason")) for r in mine}
            out.append(f"{_label(method)}: {'; '.join(sorted(reasons))}.")
            continue
        n = max(r.get("n") or 0 for r in ok)
        top = [r for r in ok if r.get("n") == n]
        comps = [_metric(r, "components") for r in top]
        genera = [_metric(r, "genus") for r in top if _metric(r, "genus") is not None]
        selfx = [_metric(r, "self_intersections") or 0 for r in top]
        clouds = f"{len(top)} clouds" if len(top) > 1 else top[0]["cloud"]
        text = (f"{_label(method)} at {_size_label(n)} points ({clouds}): {_span(comps)} "
                + ("components" if max(comps) != 1 else "component"))
        if genera:
            text += f", genus {_span(genera)}"
        if max(selfx):
            text += f", up to {max(selfx):,} self-intersecting face pairs"
        enclosed = [_metric(r, "enclosed") for r in top if _metric(r, "enclosed") is not None]
        if enclosed:
            text += f", {_span(enclosed, _pct)} of the points enclosed"
        out.append(text + ".")
    return ("What artists use instead: " + " ".join(out)) if out else ""


def reading(results) -> str:
    rows = results["rows"]
    sizes = sorted({r.get("n") for r in _ok_rows(rows, "foil") if (r.get("n") or 0) > 100})
    sentences = [_coverage(results), _validity(rows), _enclosing(rows), _speed(results),
                 _accuracy(rows, sizes[-1]) if sizes else "", _angles(rows), _blender(rows)]
    return "\n\n".join(s for s in sentences if s)
