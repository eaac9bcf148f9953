"""Worker processes started ahead of their turn (the timed phase of bench/run.py).

A worker's process start, its library's import and its cloud's loading are not timed, but done one
after the other they cost the default run about 110 s (Open3D's import alone is about 0.7 s a
run). So the next run's worker is started while the current run is timed: it gets as far as its
method and waits for ``go`` on stdin (``worker.py --wait-for-go``). The method itself still runs
alone: at most one other process, importing or idle, shares the machine with a timed run. A
concurrent Open3D import changed neither CGAL's times on the 20k bunny (2.59 s alone, 2.57 s with
it, six runs each) nor on the 2k bunny (0.143 s both).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

CANCEL_WAIT_S = 30.0   # a cancelled worker that is still importing gets this long to exit


def thread_env(threads: int) -> dict:
    """Environment that holds OpenMP, OpenBLAS and MKL to ``threads`` threads."""
    n = str(threads)
    return dict(os.environ, PYTHONUNBUFFERED="1", OMP_NUM_THREADS=n, OPENBLAS_NUM_THREADS=n,
                MKL_NUM_THREADS=n, NUMEXPR_NUM_THREADS=n)


class Launch:
    """One worker process, started with ``--wait-for-go`` in its own session, output to
    ``log_path``; ``go`` runs it to the end, ``cancel`` lets it exit without running."""

    def __init__(self, cmd: list[str], log_path: str, env: dict):
        self._log = open(log_path, "wb")
        self.proc = subprocess.Popen(cmd + ["--wait-for-go"], stdin=subprocess.PIPE,
                                     stdout=self._log, stderr=subprocess.STDOUT, env=env,
                                     start_new_session=True, cwd=ROOT)

    def _tell(self, word: bytes | None) -> None:
        try:
            if word:
                self.proc.stdin.write(word)
            self.proc.stdin.close()
        except (BrokenPipeError, OSError):   # it has ended already: its record says why
            pass

    def go(self, timeout: float) -> tuple[subprocess.Popen, bool, float]:
        """Start the method and wait for the process to end, at most ``timeout`` seconds from now
        (then its whole group is killed). Returns the process, whether it timed out, and the
        seconds from the go to its end."""
        t0 = time.perf_counter()
        self._tell(b"go\n")
        timed_out = False
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self._kill()
            timed_out = True
        self._log.close()
        return self.proc, timed_out, time.perf_counter() - t0

    def cancel(self) -> None:
        """End of input: the worker exits before its method (killed if it does not, in time)."""
        self._tell(None)
        try:
            self.proc.wait(timeout=CANCEL_WAIT_S)
        except subprocess.TimeoutExpired:
            self._kill()
        self._log.close()

    def _kill(self) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait()
