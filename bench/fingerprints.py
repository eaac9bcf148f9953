"""Fingerprints of the foil's meshes on the benchmark's clouds: a refactor that must not change
behaviour prints the same lines before and after.

    .venv/bin/python bench/fingerprints.py                      # the 2k and 2k-noisy tiers
    .venv/bin/python bench/fingerprints.py bunny-20000-0.0      # chosen clouds: NAME-SIZE-NOISE
    .venv/bin/python bench/fingerprints.py --out DIR            # also keep each result as .npz

Each line is a cloud, its iterations, final vertices, seconds, and the first 12 hex digits of the
SHA-1 of the final vertices, faces and every recorded frame. One query thread, as bench/run.py.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import time

import numpy as np

import cases
from sampling import make_cloud

from foil_addon.core import FoilParams, wrap
from foil_addon.core.geometry import parallel


def default_jobs() -> list[str]:
    jobs = [f"{spec.name}-2000-0.0" for spec in cases.CLOUDS]
    return jobs + [f"{spec.name}-2000-0.005" for spec in cases.CLOUDS if "2k-noisy" in spec.tags]


def fingerprint(result) -> str:
    digest = hashlib.sha1()
    for array in (result.vertices, result.faces, result.frames):
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()[:12]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("clouds", nargs="*", help="NAME-SIZE-NOISE, e.g. bunny-20000-0.0")
    ap.add_argument("--out", help="folder for each result as NAME-SIZE-NOISE.npz")
    args = ap.parse_args(argv)
    parallel.QUERY_WORKERS = 1
    specs = {spec.name: spec for spec in cases.CLOUDS}
    for job in args.clouds or default_jobs():
        name, size, noise = job.rsplit("-", 2)
        cloud = make_cloud(specs[name], int(size), float(noise), cases.SEED)
        start = time.perf_counter()
        result = wrap(cloud["points"], FoilParams())
        seconds = time.perf_counter() - start
        print(f"{job:28s} {result.iterations:5d} it {len(result.vertices):7d} V {seconds:8.1f} s "
              f"{fingerprint(result)}", flush=True)
        if args.out:
            os.makedirs(args.out, exist_ok=True)
            np.savez(os.path.join(args.out, job + ".npz"), vertices=result.vertices,
                     faces=result.faces, frames=result.frames)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
