"""The batch's Blender route (``batch IN_DIR -o OUT_DIR --blend``): animated .blend files (shape
keys) instead of meshes, each file wrapped by its own headless Blender, started by the Dask task
(``BLENDER -b --factory-startup --addons foil --command foil IN -o OUT.blend`` with the batch's
parameters), in its own process group so ``--timeout`` kills Blender and all it started.

The .blend is written under a temporary name and renamed, with the record last (``resume``), so
a rerun skips it. The row's figures come from the command's summary line; the mesh checks
(valid, enclosed share) would need the .blend read back in Blender and are "n/a". The process
spawning lives here, in the batch the add-on's zip leaves out, never in the add-on.
Shown by tests/batch/test_batch_blend.py.
"""

from __future__ import annotations

import hashlib
import os
import platform
import re
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from ..params import FoilParams
from .discovery import Job
from .report import failed_row, new_row
from .resume import write_atomically, write_record

BLEND_SUFFIX = ".blend"
# --factory-startup reads no user preferences, so no extension is enabled: name the add-on. An
# extension installed from disk or the Preferences lives in the "user_default" repository.
ADDON_MODULE = "bl_ext.user_default.foil"
NOT_CHECKED = "n/a"          # the mesh checks need the .blend read back: not done here
_SUMMARY = re.compile(r"foil: '.*': (\d+) vertices, \d+ fixed, (\d+) iterations "
                      r"\((converged|not converged)\)")


class BlenderMissing(ValueError):
    """No Blender executable where the command line said (or $BLENDER, or PATH)."""


class BlenderFailed(Exception):
    def __init__(self, failure: str, error: str):
        super().__init__(error)
        self.failure = failure


def find_blender(path: str | None = None) -> str:
    """The Blender executable: ``path``, else $BLENDER, else ``blender`` on PATH."""
    wanted = path or os.environ.get("BLENDER") or "blender"
    found = shutil.which(wanted)
    if found is None:
        raise BlenderMissing(f"--blend needs Blender: no executable {wanted!r} (give "
                             "--blender PATH, set $BLENDER, or put blender on PATH)")
    return os.path.abspath(found)


def foil_options(params: FoilParams) -> list[str]:
    """Every FoilParams field as an option of the add-on's ``foil`` command, so Blender wraps
    with exactly the parameters the record names (a preset resolved here, not in Blender)."""
    from ... import paramspec
    options = []
    for name, value in params.as_dict().items():
        flag = paramspec.BY_NAME[name].cli_flag
        if isinstance(value, bool):
            options.append(flag if value else "--no-" + flag[2:])
        else:
            options += [flag, "auto" if value is None else repr(value) if isinstance(value, float)
                        else str(value)]
    return options


def _reason(code: int, stdout: str, stderr: str) -> str:
    """The command's own error line if it printed one, else the last line Blender printed."""
    lines = [line.strip() for line in (stderr + "\n" + stdout).splitlines() if line.strip()]
    ours = [line for line in lines if line.startswith("foil: error:")]
    if ours:
        return ours[-1][len("foil: error:"):].strip()
    status = f"killed by signal {-code}" if code < 0 else f"exit status {code}"
    return f"Blender ended with {status}" + (f": {lines[-1]}" if lines else ", printing nothing")


def _kill_group(process: subprocess.Popen) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)   # Blender and whatever it started
    except ProcessLookupError:
        pass
    process.communicate()


def run_blender(command: list[str], timeout: float | None) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``command`` in a new process group, killed as a group
    past ``timeout`` (BlenderFailed) or if this worker is interrupted."""
    process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, errors="replace",
                               start_new_session=True)
    try:
        stdout, stderr = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(process)
        raise BlenderFailed("timeout", f"ran past the time limit of {timeout:g} s (--timeout); "
                                       "its Blender was killed") from None
    except BaseException:
        _kill_group(process)
        raise
    return process.returncode, stdout, stderr


@dataclass(frozen=True)
class BlendTask:
    """What a Dask worker does with one input on the Blender route; called as ``task.wrap_file``
    is (``runner.run_jobs``), returning the report row."""

    blender: str
    addon: str = ADDON_MODULE

    def command(self, source: str, output: str, params: FoilParams) -> list[str]:
        return [self.blender, "-b", "--factory-startup", "--addons", self.addon,
                "--command", "foil", source, "-o", output, *foil_options(params)]

    def __call__(self, job: Job, params: FoilParams, timeout: float | None = None) -> dict:
        start = time.perf_counter()
        figures = {"worker": f"{platform.node()}:{os.getpid()}", "valid": NOT_CHECKED,
                   "closed_manifold": NOT_CHECKED, "self_intersecting": NOT_CHECKED,
                   "enclosed_share": NOT_CHECKED}
        printed = []

        def wrap_into(temporary: str) -> None:
            try:
                code, stdout, stderr = run_blender(self.command(job.source, temporary, params),
                                                   timeout)
            finally:  # what a killed Blender was saving (it writes NAME@, then renames)
                Path(temporary + "@").unlink(missing_ok=True)
            printed.append(stdout)
            if code != 0 or not os.path.isfile(temporary):
                raise BlenderFailed("error", _reason(code, stdout, stderr) if code != 0 else
                                    "Blender ended with exit status 0 but wrote no .blend")

        try:
            if hashlib.sha256(Path(job.source).read_bytes()).hexdigest() != job.sha256:
                raise BlenderFailed("error", "the file changed while the batch ran; run it again")
            write_atomically(job.mesh, wrap_into)
        except (BlenderFailed, OSError) as exc:
            failure = exc.failure if isinstance(exc, BlenderFailed) else "error"
            return failed_row(job.relative, failure, str(exc),
                              seconds=round(time.perf_counter() - start, 3), **figures)
        found = _SUMMARY.search(printed[0])
        if found:
            figures.update(vertices=int(found.group(1)), iterations=int(found.group(2)),
                           converged=found.group(3) == "converged")
        row = new_row(job.relative, status="done", seconds=round(time.perf_counter() - start, 3),
                      mesh=job.mesh, **figures)
        write_record(job, params.as_dict(), [job.mesh], row)
        return row
