"""results.csv: one flat line per run, every figure (BENCHMARKS.md shows a selection)."""

from __future__ import annotations

import csv


CSV_FIELDS = ("case", "cloud", "n", "noise", "method", "status", "reason", "time_s", "convert_s",
              "import_s", "peak_mib", "peak_increase_mib", "faces", "closed", "edge_manifold",
              "vertex_manifold", "oriented", "components", "genus", "closed_components", "closed_genus",
              "self_intersections",
              "enclosed", "on_surface", "point_dist_max", "point_dist_mean", "chamfer", "hausdorff",
              "min_angle_min", "min_angle_p5", "min_angle_mean", "iterations", "s_per_iteration",
              "metrics_status")


def flat_row(row: dict) -> dict:
    m = row.get("metrics") or {}
    extra = row.get("extra") or {}
    out = {k: row.get(k) for k in ("case", "cloud", "n", "noise", "method", "status", "reason",
                                   "time_s", "convert_s", "import_s", "metrics_status")}
    out["peak_mib"] = row["peak_kib"] / 1024 if row.get("peak_kib") else None
    out["peak_increase_mib"] = (row["peak_increase_kib"] / 1024
                                if row.get("peak_increase_kib") is not None else None)
    for k in CSV_FIELDS:
        if k not in out:
            out[k] = m.get(k, extra.get(k))
    return out


def write_csv(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(flat_row(r))
