"""One case's cloud, built the same way for every method (bench/run.py saves it for the workers)."""

from __future__ import annotations

import os

import numpy as np


def _clouds_module():
    """foil_testkit.clouds; BENCH_CLOUDS_MODULE names a stand-in module (for testing the harness)."""
    import importlib

    return importlib.import_module(os.environ.get("BENCH_CLOUDS_MODULE", "foil_testkit.clouds"))


def make_cloud(spec, n, noise, seed):
    """Build one cloud with foil_testkit.clouds; returns a dict of arrays, or raises.

    Noise is added here, the same way for every source: Gaussian, sigma = ``noise`` times the bounding-box
    diagonal of the true surface, from its own seed. ``diag`` (what every distance is divided by) is that
    diagonal too, so clean and noisy rows compare.
    """
    clouds = _clouds_module()
    kind, _, name = spec.source.partition(":")
    if kind == "analytic":
        fn = getattr(clouds, name)
        cloud = fn() if spec.fixed else fn(n=n, seed=seed)
    elif kind == "model":
        path = clouds.model_path(name)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"skipped: {path} is absent (../shared/models)")
        cloud = clouds.load_model(name, n=n, seed=seed)
    else:
        raise ValueError(f"unknown cloud source {spec.source!r}")
    points = np.asarray(cloud.points, dtype=np.float64).reshape(-1, 3)
    tv = np.asarray(cloud.true_vertices, np.float64).reshape(-1, 3)
    tf = np.asarray(cloud.true_faces, np.int64).reshape(-1, 3)
    ref = tv if len(tv) else points
    diag = float(np.linalg.norm(ref.max(axis=0) - ref.min(axis=0)))
    if noise:
        rng = np.random.default_rng(seed + 1_000_003)
        points = points + rng.normal(scale=noise * diag, size=points.shape)
    return {
        "points": points, "true_vertices": tv, "true_faces": tf,
        "spacing": float(clouds.mean_spacing(points)), "diag": diag, "n": len(points), "noise": noise,
    }


def one_cloud(doc: str, argv=None, size: int = 20_000):
    """``--cloud`` and ``--size`` for the scripts that study the foil on one benchmark cloud
    (bench/cases.py's seed, no noise), on one query thread as bench/run.py holds it: (args, cloud)."""
    import argparse

    import cases  # bench/cases.py (this folder)
    from foil_addon.core.geometry import parallel

    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--cloud", default="bunny")
    ap.add_argument("--size", type=int, default=size)
    args = ap.parse_args(argv)
    parallel.QUERY_WORKERS = 1
    return args, make_cloud(cases.cloud(args.cloud), args.size, 0.0, cases.SEED)
