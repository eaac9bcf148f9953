"""``python -m foil_addon.core batch IN_DIR -o OUT_DIR [options]``: every point file under IN_DIR
wrapped into OUT_DIR at the same relative path, on Dask, resumable, with a report; with
``--blend``, an animated .blend per file, each from its own headless Blender (``blend``).

Exit status: 0 every file done or skipped, 1 some file failed (see OUT_DIR/report.csv), 2 bad
command line, Dask or Blender missing. Shown by tests/batch/test_batch.py and
test_batch_blend.py.
"""

from __future__ import annotations

import argparse
import io
import sys
import time
from pathlib import Path

from ..fileio.pointio import MESH_SUFFIXES, POINT_SUFFIXES
from ..params import FoilParams
from .blend import BLEND_SUFFIX, BlendTask, find_blender
from .discovery import find_jobs
from .report import Progress, failed_row, write_report
from .resume import finished_row, remove_partials
from .runner import DaskMissing, connect, memory_limit, require_dask, run_jobs
from .task import wrap_file

REPORT_EVERY = 2.0   # seconds between rewrites of the report while the batch runs
_TRUE, _FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m foil_addon.core batch",
        description="Wrap every point file under IN_DIR into OUT_DIR (same relative paths) on "
                    "a Dask cluster; files whose outputs match their input and parameters are "
                    "skipped, so a killed batch resumes where it stopped.")
    parser.add_argument("input", metavar="IN_DIR", help="folder searched recursively")
    parser.add_argument("-o", "--output", metavar="OUT_DIR", required=True,
                        help="folder for the meshes, report.csv and report.json")
    parser.add_argument("--pattern", default="*",
                        help=f"file name pattern (default: every {' '.join(POINT_SUFFIXES)} file)")
    parser.add_argument("--format", choices=[s[1:] for s in MESH_SUFFIXES], default="ply",
                        help="mesh format (default ply)")
    parser.add_argument("--frames", action="store_true",
                        help="also write the recorded frames as NAME.frames.npz, for animation")
    parser.add_argument("--blend", action="store_true",
                        help="an animated .blend (shape keys) per file instead of a mesh, each "
                             "from its own 'BLENDER -b --command foil' process")
    parser.add_argument("--blender", metavar="PATH",
                        help="the Blender executable for --blend (default: $BLENDER, else "
                             "blender on PATH; the same path on every worker)")
    parser.add_argument("--preset", help="a named parameter set of presets.json")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a FoilParams field (repeatable; 'auto' for None), over the preset")
    parser.add_argument("--workers", type=int,
                        help="local worker processes (default: one per core)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="an existing Dask scheduler, e.g. tcp://host:8786 (IN_DIR and "
                             "OUT_DIR must be at the same paths on its workers)")
    parser.add_argument("--timeout", type=float, metavar="S", help="seconds allowed per file")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress line")
    return parser


def _value(spec, text: str):
    text = text.strip()
    if spec.nullable and text.lower() in ("auto", "none"):
        return None
    if spec.kind is bool:
        if text.lower() not in _TRUE + _FALSE:
            raise ValueError(f"{spec.name} must be true or false, got {text!r}")
        return text.lower() in _TRUE
    try:
        return spec.kind(text)
    except ValueError:
        raise ValueError(f"{spec.name} must be {spec.kind.__name__}, got {text!r}") from None


def batch_params(preset: str | None, pairs: list[str]) -> FoilParams:
    """The preset's values (presets.json, through the add-on's bpy-free loader), then each
    NAME=VALUE over them; ValueError naming what is wrong."""
    from ... import paramspec, presets
    try:
        values = presets.preset_values(preset) if preset else {}
    except KeyError as exc:
        raise ValueError(exc.args[0]) from None
    for pair in pairs:
        name, sep, text = pair.partition("=")
        name = name.strip().lstrip("-").replace("-", "_")
        if not sep or name not in paramspec.BY_NAME:
            raise ValueError(f"--param {pair!r}: want NAME=VALUE with NAME one of "
                             f"{', '.join(paramspec.BY_NAME)}")
        values[name] = _value(paramspec.BY_NAME[name], text)
    return paramspec.params_from_values(values)


def main(argv=None) -> int:
    ns = build_parser().parse_args(argv)
    try:
        require_dask()
        params = batch_params(ns.preset, ns.param)
        if ns.workers is not None and ns.workers < 1:
            raise ValueError("--workers must be at least 1")
        if ns.timeout is not None and not ns.timeout > 0:
            raise ValueError("--timeout must be positive")
        if ns.blend and ns.frames:
            raise ValueError("--frames is for meshes: a .blend has the frames as shape keys")
        task = BlendTask(find_blender(ns.blender)) if ns.blend else wrap_file
        suffix = BLEND_SUFFIX if ns.blend else "." + ns.format
        jobs, refused = find_jobs(ns.input, ns.output, ns.pattern, suffix, ns.frames)
    except (ValueError, OSError, DaskMissing) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out_dir = Path(ns.output)
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_partials(out_dir)
    rows = [failed_row(relative, "refused", why) for relative, why in refused]
    pending = []
    for job in jobs:
        row = finished_row(job, params.as_dict())
        if row is None:
            pending.append(job)
        else:
            rows.append({**row, "status": "skipped"})
    progress = Progress(len(jobs) + len(refused), skipped=len(rows) - len(refused),
                        stream=io.StringIO() if ns.quiet else None)
    for row in rows[:len(refused)]:
        progress.update(row)
    written = [time.perf_counter()]

    def on_row(row: dict) -> None:
        rows.append(row)
        progress.update(row)
        if time.perf_counter() - written[0] > REPORT_EVERY:
            write_report(out_dir, rows)
            written[0] = time.perf_counter()

    try:
        if pending:
            with connect(workers=ns.workers, scheduler=ns.scheduler,
                         memory=memory_limit(pending, params)) as client:
                run_jobs(client, pending, params, ns.timeout, on_row, task)
    except OSError as exc:  # TimeoutError too: no scheduler at that address
        print(f"error: no Dask scheduler to run on ({ns.scheduler or 'local'}): {exc}",
              file=sys.stderr)
        return 2
    finally:  # also when interrupted: the files done so far are in the report
        write_report(out_dir, rows)
    failed = [r for r in rows if r["status"] == "failed"]
    if not ns.quiet:
        done = sum(r["status"] == "done" for r in rows)
        print(f"{done} wrapped, {len(rows) - done - len(failed)} skipped, {len(failed)} failed; "
              f"report: {out_dir / 'report.csv'}")
        for row in failed:
            print(f"  {row['input']}: {row['failure']}: {row['error']}", file=sys.stderr)
    return 1 if failed else 0
