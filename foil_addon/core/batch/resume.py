"""What makes a batch resumable: outputs written under a temporary name and renamed into place,
and a record per input, written last, that says which input and parameters made them.

An input is skipped when its record names the same input hash and parameters and every output
it lists is there with the size it had; anything less (no record, a killed run, a changed file or
parameter) wraps it again. A killed run leaves at most ``.NAME.partial-XXXXXXXX.EXT`` files,
removed by the next run. Shown by tests/batch/test_batch.py (the rerun and the kill).
"""

from __future__ import annotations

import json
import os
import re
import uuid
from pathlib import Path

from .discovery import Job

RECORD_VERSION = 1
_PARTIAL = re.compile(r"^\..+\.partial-[0-9a-f]{8}(\.[A-Za-z0-9]+)+$")


def partial_name(path) -> str:
    """A hidden name beside ``path``, ending in its suffixes (the writers check them)."""
    path = Path(path)
    suffixes = "".join(path.suffixes[-2:]) if path.name.endswith(".frames.npz") else path.suffix
    stem = path.name[: len(path.name) - len(suffixes)]
    return str(path.with_name(f".{stem}.partial-{uuid.uuid4().hex[:8]}{suffixes}"))


def write_atomically(path, write) -> int:
    """``write(temporary_path)``, flush it to disk, then rename it to ``path``; its size in bytes.
    A crash at any moment leaves either no file at ``path`` or the finished one."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    temporary = partial_name(path)
    try:
        write(temporary)
        with open(temporary, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return os.path.getsize(path)


def write_record(job: Job, params: dict, outputs: list[str], row: dict) -> None:
    """Mark ``job`` done: its input hash, parameters, outputs with their sizes, and report row."""
    record = {"version": RECORD_VERSION, "input": job.relative, "sha256": job.sha256,
              "params": params, "outputs": {p: os.path.getsize(p) for p in outputs}, "row": row}
    text = json.dumps(record, indent=1, sort_keys=True)
    write_atomically(job.record, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def finished_row(job: Job, params: dict) -> dict | None:
    """The report row recorded for ``job`` if its outputs are still valid for these inputs."""
    try:
        record = json.loads(Path(job.record).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    wanted = [job.mesh] + ([job.frames] if job.frames else [])
    outputs = record.get("outputs", {}) if isinstance(record, dict) else {}
    if (record.get("version") != RECORD_VERSION or record.get("sha256") != job.sha256
            or record.get("params") != params or any(p not in outputs for p in wanted)):
        return None
    for path, size in outputs.items():
        if not os.path.isfile(path) or os.path.getsize(path) != size:
            return None
    return record.get("row")


def remove_partials(out_dir) -> int:
    """Delete what killed runs left half-written under ``out_dir``; how many files."""
    removed = 0
    for path in Path(out_dir).rglob(".*.partial-*"):
        if path.is_file() and _PARTIAL.match(path.name):
            path.unlink(missing_ok=True)
            removed += 1
    return removed
