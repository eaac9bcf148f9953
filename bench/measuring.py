"""The figures of the saved meshes, measured by long-lived worker processes (untimed phase).

A process start and an import of foil_addon.core cost about 0.7 s, about half of what a 2,000-point
mesh's figures take, so each thread of bench/run.py keeps one ``worker.py --metrics-server``
process and sends it mesh after mesh. A mesh not measured within its limit kills that process,
as a process of its own would be killed, and the next mesh starts a new one.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


class MetricsServers:
    """One measuring process per calling thread; ``measure`` returns a mesh's figures record."""

    def __init__(self, python: str, env: dict, log_dir: str):
        self.python, self.env, self.log_dir = python, env, log_dir
        self._local = threading.local()
        self._started: list[subprocess.Popen] = []
        self._lock = threading.Lock()

    def __enter__(self) -> "MetricsServers":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _server(self) -> subprocess.Popen:
        proc = getattr(self._local, "proc", None)
        if proc is None or proc.poll() is not None:
            with self._lock:
                log_path = os.path.join(self.log_dir, f"metrics-server-{len(self._started)}.log")
                with open(log_path, "ab") as log:
                    proc = subprocess.Popen([self.python, os.path.join(HERE, "worker.py"),
                                             "--metrics-server"],
                                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                            stderr=log, env=self.env, cwd=ROOT,
                                            start_new_session=True)
                self._started.append(proc)
            self._local.proc = proc
        return proc

    def measure(self, cloud_path: str, out_prefix: str, timeout: float) -> dict:
        """The figures of ``<out_prefix>.mesh.npz`` (status in 'metrics_status'), as
        ``<out_prefix>.metrics.json`` holds them; 'metrics_process_s' is the seconds from the
        request to the answer."""
        path = out_prefix + ".metrics.json"
        if os.path.exists(path):
            os.unlink(path)
        proc = self._server()
        t0 = time.perf_counter()
        line = None                      # None: no answer in time; b"": the process ended
        try:
            proc.stdin.write((json.dumps({"cloud": cloud_path, "out": out_prefix}) + "\n").encode())
            proc.stdin.flush()
            if select.select([proc.stdout], [], [], timeout)[0]:
                line = proc.stdout.readline()
        except OSError:                  # it had ended before the request
            line = b""
        elapsed = time.perf_counter() - t0
        if line is None or line == b"":
            _end(proc, kill=line is None)
        rec = {}
        if os.path.exists(path):
            with open(path) as fh:
                rec = json.load(fh)
        rec["metrics_process_s"] = elapsed
        if line is None:
            rec["metrics_status"] = f"timeout: figures unfinished after {timeout:.0f} s"
        elif line.strip() != b"done" and rec.get("metrics_status") != "ok" \
                and not str(rec.get("metrics_status", "")).startswith("failed"):
            rec["metrics_status"] = f"crashed during the figures (exit {proc.returncode})"
        rec.pop("metrics_traceback", None)
        rec.pop("pid", None)
        return rec

    def close(self) -> None:
        """End every process: end of input, then a kill for any that does not stop."""
        for proc in self._started:
            try:
                proc.stdin.close()
                proc.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                pass
            _end(proc, kill=proc.poll() is None)


def _end(proc: subprocess.Popen, kill: bool) -> None:
    """Wait for ``proc`` (killed first with ``kill``) and close its pipes."""
    if kill:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait()
    for pipe in (proc.stdin, proc.stdout):
        try:
            pipe.close()
        except OSError:          # unflushed input to a process that has gone
            pass
