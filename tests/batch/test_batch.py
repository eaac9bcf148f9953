"""The batch command on a local Dask cluster of 2 workers (issue 41's "Done means"): failures
are isolated and reported, a rerun skips what is done and retries what failed, and a batch killed
mid-run resumes to the outputs of an uninterrupted run with no half file under a final name."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

from foil_addon.core import FoilParams, wrap  # noqa: E402
from foil_addon.core.batch.cli import main  # noqa: E402
from foil_addon.core.fileio.plyio import write_ply  # noqa: E402
from foil_addon.core.fileio.pointio import read_mesh  # noqa: E402
from foil_testkit import clouds  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PARAMS = ["--param", "target_vertices=100", "--param", "max_iterations=400"]
GOOD = ("a.npy", "b.xyz", "c.ply", "sub/d.csv")


def _small(seed: int) -> np.ndarray:
    return clouds.sphere(n=100, seed=seed).points


def _save(path: Path, points: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".npy":
        np.save(path, points)
    elif path.suffix == ".ply":
        write_ply(path, points, np.zeros((0, 3), dtype=np.int64))
    else:
        np.savetxt(path, points, delimiter="," if path.suffix == ".csv" else " ")


def _report(out: Path) -> dict:
    return {row["input"]: row for row in json.loads((out / "report.json").read_text())["rows"]}


def _calibrated_timeout() -> float:
    """Six times a small cloud's wrap here and now: the small files pass on a loaded machine, and
    the bigger cloud with far outliers (ten times the iterations, 35 times the time) does not."""
    params = FoilParams(target_vertices=100, max_iterations=400)
    wrap(_small(9), params)
    start = time.perf_counter()
    wrap(_small(9), params)
    return max(0.5, 6 * (time.perf_counter() - start))


def test_failures_are_reported_and_a_rerun_skips_the_done_and_retries_the_failed(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    for seed, name in enumerate(GOOD, start=1):
        _save(src / name, _small(seed))
    (src / "broken.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 9\n")
    slow = np.r_[clouds.sphere(n=5000, seed=5).points, [[50.0, 0.0, 0.0], [-30.0, 20.0, 0.0]]]
    _save(src / "sub" / "outlier.npy", slow)
    timeout = _calibrated_timeout()
    command = [str(src), "-o", str(out), "--workers", "2", "--timeout", f"{timeout:.3f}", "-q",
               *PARAMS]

    assert main(command) == 1
    rows = _report(out)
    assert sorted(rows) == sorted([*GOOD, "broken.ply", "sub/outlier.npy"])
    assert {name for name, row in rows.items() if row["status"] == "done"} == set(GOOD), \
        (timeout, {name: (row["seconds"], row["error"]) for name, row in rows.items()})
    assert (rows["broken.ply"]["failure"], rows["sub/outlier.npy"]["failure"]) == \
        ("unreadable", "timeout")
    assert "broken.ply" in rows["broken.ply"]["error"]
    assert "--timeout" in rows["sub/outlier.npy"]["error"]
    meshes = {name: out / Path(name).with_suffix(".ply") for name in GOOD}
    for name, path in meshes.items():
        V, F = read_mesh(path)
        assert (rows[name]["vertices"], rows[name]["faces"]) == (len(V), len(F))
        assert rows[name]["valid"] and rows[name]["enclosed_share"] == 1.0
    assert not (out / "broken.ply").exists() and not (out / "sub" / "outlier.ply").exists()
    stamps = {name: path.stat().st_mtime_ns for name, path in meshes.items()}

    _save(src / "broken.ply", _small(6))  # repaired: the rerun must try it again
    assert main(command) == 1
    again = _report(out)
    assert {name for name, row in again.items() if row["status"] == "skipped"} == set(GOOD)
    assert {name: path.stat().st_mtime_ns for name, path in meshes.items()} == stamps
    assert again["broken.ply"]["status"] == "done" and (out / "broken.ply").is_file()
    assert again["sub/outlier.npy"]["failure"] == "timeout"


def _finished_names(out: Path) -> set:
    return {p.relative_to(out).as_posix() for p in out.rglob("*")
            if p.is_file() and not p.name.startswith(".")}


def _same_output(path: Path, reference: Path) -> bool:
    if path.name.endswith(".npz"):  # zip members carry the time of writing: compare the arrays
        with np.load(path) as a, np.load(reference) as b:
            return sorted(a.files) == sorted(b.files) and all(np.array_equal(a[k], b[k]) for k in a.files)
    return path.read_bytes() == reference.read_bytes()


def test_a_killed_batch_resumes_to_the_outputs_of_an_uninterrupted_one(tmp_path):
    src, ref, out = tmp_path / "in", tmp_path / "ref", tmp_path / "out"
    names = [f"s{i}.npy" for i in range(4)] + ["sub/t0.xyz", "sub/t1.xyz"]
    for seed, name in enumerate(names, start=1):
        _save(src / name, _small(seed))
    options = ["--workers", "2", "--frames", "-q", *PARAMS]
    assert main([str(src), "-o", str(ref), *options]) == 0
    outputs = sorted(n for n in _finished_names(ref) if not n.startswith("report.")
                     and not n.endswith(".foil.json"))
    assert len(outputs) == 2 * len(names)  # a mesh and its frames each

    batch = subprocess.Popen([sys.executable, "-m", "foil_addon.core", "batch", str(src), "-o",
                              str(out), *options], cwd=ROOT, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    workers = []
    try:  # until the first file is done, every output under a final name must be a whole one
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and batch.poll() is None:
            finished = _finished_names(out) if out.exists() else set()
            for name in finished & set(outputs):
                assert _same_output(out / name, ref / name), name
            if any(name.endswith(".foil.json") for name in finished):
                break
            time.sleep(0.005)
        workers = psutil.Process(batch.pid).children(recursive=True)
    finally:
        batch.kill()
        batch.wait()
    assert batch.returncode == -9, "the batch ended before any file was done: nothing to kill"
    gone, alive = psutil.wait_procs(workers, timeout=20)
    for proc in alive:
        proc.kill()
    assert not alive, "worker processes outlived the killed batch"

    finished = _finished_names(out)
    for name in finished & set(outputs):  # and so after the kill
        assert _same_output(out / name, ref / name), name
    done_before = {n for n in finished if n.endswith(".foil.json")}
    assert 1 <= len(done_before) < len(names)

    assert main([str(src), "-o", str(out), *options]) == 0
    rows = _report(out)
    skipped = {name for name, row in rows.items() if row["status"] == "skipped"}
    assert len(skipped) == len(done_before)
    assert all(row["status"] in ("done", "skipped") for row in rows.values())
    assert set(outputs) <= _finished_names(out)
    for name in outputs:
        assert _same_output(out / name, ref / name), name
    assert not [p for p in out.rglob(".*") if p.is_file()], "half-written files were left"
