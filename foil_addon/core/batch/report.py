"""The batch report (``OUT_DIR/report.csv`` and ``report.json``, one row per input) and the
progress line. Rewritten atomically as files finish, so a killed run leaves the last good one.
Shown by tests/batch/test_batch.py.
"""

from __future__ import annotations

import csv
import io
import json
import sys
import time
from pathlib import Path

from .resume import write_atomically

FIELDS = ("input", "status", "failure", "error", "points", "vertices", "faces", "iterations",
          "converged", "message", "seconds", "peak_memory_mib", "estimated_memory_mib", "valid",
          "closed_manifold", "self_intersecting", "enclosed_share", "mesh", "worker")
"""status: done, skipped (an earlier run's outputs are still valid) or failed; failure: why,
in one word (unreadable, refused, timeout, memory, worker-died, error), error: the message."""


def new_row(relative: str, **values) -> dict:
    row = dict.fromkeys(FIELDS)
    row.update(input=relative, **values)
    return row


def failed_row(relative: str, failure: str, error: str, **values) -> dict:
    return new_row(relative, status="failed", failure=failure, error=error, **values)


def write_report(out_dir, rows: list[dict]) -> None:
    """report.csv and report.json in ``out_dir``, rows sorted by input."""
    rows = sorted(rows, key=lambda r: r["input"])
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: ("" if r.get(k) is None else r.get(k)) for k in FIELDS} for r in rows)
    summary = {s: sum(r["status"] == s for r in rows) for s in ("done", "skipped", "failed")}
    document = json.dumps({"summary": summary, "rows": rows}, indent=1)
    write_atomically(Path(out_dir) / "report.csv",
                     lambda tmp: Path(tmp).write_text(text.getvalue(), encoding="utf-8"))
    write_atomically(Path(out_dir) / "report.json",
                     lambda tmp: Path(tmp).write_text(document, encoding="utf-8"))


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class Progress:
    """``[#####.....] 12/40 done 11, failed 1, ETA 0:03:20`` on stderr: redrawn in place on a
    terminal, one line per finished file otherwise (logs, CI)."""

    def __init__(self, total: int, skipped: int = 0, stream=None, width: int = 30):
        self.total, self.skipped, self.width = total, skipped, width
        self.done = self.failed = 0
        self.stream = stream or sys.stderr
        self.inline = getattr(self.stream, "isatty", lambda: False)()
        self.started = time.perf_counter()

    def update(self, row: dict) -> None:
        if row["status"] == "failed":
            self.failed += 1
        else:
            self.done += 1
        finished = self.done + self.failed
        elapsed = time.perf_counter() - self.started
        left = self.total - self.skipped - finished
        eta = _clock(elapsed / finished * left) if finished else "?"
        count = self.skipped + finished
        bar = "#" * (self.width * count // max(self.total, 1))
        line = (f"[{bar:.<{self.width}}] {count}/{self.total} done {self.done}, skipped "
                f"{self.skipped}, failed {self.failed}, ETA {eta}")
        if self.inline:
            self.stream.write("\r" + line + ("\n" if left == 0 else ""))
        else:
            status = row["status"] + (f" ({row['failure']}: {row['error']})" if row["failure"] else "")
            self.stream.write(f"{line}  {row['input']}: {status}\n")
        self.stream.flush()
