"""The report's figure: each method's time against the cloud's size (bench/report.py)."""

from __future__ import annotations

import os
from statistics import median

from tables import _label, _methods_in, _ok_rows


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
