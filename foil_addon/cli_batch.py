"""``blender -b --command foil batch IN_DIR -o OUT_DIR [--workers N] [--timeout S] [foil options]``:
every point file under IN_DIR as an animated .blend in OUT_DIR (same relative path), one Blender
process per file (``blender -b --command foil FILE -o OUT.blend``), for shape keys rather than
meshes. Resumable and reported as the core's batch (``core.batch``: the same discovery, records,
atomic outputs and report); Blender's Python has no Dask, so up to N Blender processes run side
by side from a thread pool, and ``--timeout`` ends a process that runs past it.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from .core.batch.discovery import find_jobs
from .core.batch.report import Progress, failed_row, new_row, write_report
from .core.batch.resume import finished_row, partial_name, remove_partials, write_record


def blender_command() -> list[str]:
    """How one file is wrapped: this Blender, headless, with the add-on's command."""
    import bpy
    if not bpy.app.binary_path:
        raise ValueError("the batch needs the Blender executable (not the bpy module)")
    return [bpy.app.binary_path, "-b", "--command", "foil"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="blender -b --command foil batch", description=__doc__.split("\n\n")[0],
        epilog="Any other option is passed to each file's 'blender -b --command foil FILE -o "
               "OUT.blend' (--preset, --stride, --pressure ...).")
    parser.add_argument("input", metavar="IN_DIR")
    parser.add_argument("-o", "--output", metavar="OUT_DIR", required=True)
    parser.add_argument("--pattern", default="*", help="file name pattern (default: every point file)")
    parser.add_argument("--workers", type=int, default=1, help="Blender processes at a time")
    parser.add_argument("--timeout", type=float, metavar="S", help="seconds allowed per file")
    return parser


def _wrap_one(command: list[str], job, options: list[str], timeout) -> dict:
    """Run one Blender on ``job``; its .blend appears under the final name only when done."""
    temporary = partial_name(job.mesh)
    os.makedirs(os.path.dirname(job.mesh), exist_ok=True)
    start = time.perf_counter()
    try:
        done = subprocess.run([*command, job.source, "-o", temporary, *options], timeout=timeout,
                              capture_output=True, text=True)
    except subprocess.TimeoutExpired:  # the process was killed: remove what it left
        if os.path.exists(temporary):
            os.remove(temporary)
        return failed_row(job.relative, "timeout", f"ran past the time limit of {timeout:g} s "
                          "(--timeout)", seconds=round(time.perf_counter() - start, 3))
    seconds = round(time.perf_counter() - start, 3)
    if done.returncode != 0 or not os.path.isfile(temporary):
        if os.path.exists(temporary):
            os.remove(temporary)
        lines = [line for line in done.stderr.splitlines() if line.strip()] or ["(no message)"]
        return failed_row(job.relative, "error", lines[-1].removeprefix("foil: error: "),
                          seconds=seconds)
    os.replace(temporary, job.mesh)
    summary = [line for line in done.stdout.splitlines() if line.startswith("foil: '")]
    return new_row(job.relative, status="done", seconds=seconds, mesh=job.mesh,
                   message=summary[-1].removeprefix("foil: ") if summary else None)


def main(argv: list[str]) -> int:
    """The ``foil batch`` command; exit 0 all done or skipped, 1 some failed, 2 bad usage."""
    from .cli import build_parser as file_parser
    try:
        args, options = build_parser().parse_known_args(argv)
        file_parser().parse_args(["IN", "-o", "OUT.blend", *options])  # refuse bad options now
    except SystemExit as exc:
        return int(exc.code or 0) and 2
    try:
        command = blender_command()
        jobs, refused = find_jobs(args.input, args.output, args.pattern, ".blend")
    except (ValueError, OSError) as exc:
        print(f"foil: error: {exc}", file=sys.stderr)
        return 2
    remove_partials(args.output)
    record = {"blender_options": options}
    rows = [failed_row(relative, "refused", why) for relative, why in refused]
    pending = []
    for job in jobs:
        row = finished_row(job, record)
        if row is None:
            pending.append(job)
        else:
            rows.append({**row, "status": "skipped"})
    progress = Progress(len(jobs) + len(refused), skipped=len(jobs) - len(pending))
    with ThreadPoolExecutor(max(1, args.workers)) as pool:
        futures = {pool.submit(_wrap_one, command, job, options, args.timeout): job
                   for job in pending}
        for future in as_completed(futures):
            row = future.result()
            if row["status"] == "done":
                write_record(futures[future], record, [futures[future].mesh], row)
            rows.append(row)
            progress.update(row)
            write_report(args.output, rows)
    write_report(args.output, rows)
    return 1 if any(r["status"] == "failed" for r in rows) else 0
