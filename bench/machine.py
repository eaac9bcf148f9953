"""The machine, the packages each worker Python imports and the commit, recorded with every run."""

from __future__ import annotations

import json
import os
import platform
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("numpy", "scipy", "matplotlib", "cgal", "open3d", "pymeshlab", "bpy")


def package_versions(python) -> dict:
    """The versions of PACKAGES that ``python`` imports ('not installed' for the others)."""
    code = ("import json, platform, importlib.metadata as m\n"
            "v = {'python': platform.python_version()}\n"
            f"for p in {PACKAGES!r}:\n"
            "    try: v[p] = m.version(p)\n"
            "    except Exception: v[p] = 'not installed'\n"
            "print(json.dumps(v))")
    try:
        res = subprocess.run([python, "-c", code], capture_output=True, text=True, timeout=60)
        return json.loads(res.stdout.strip().splitlines()[-1])
    except Exception as exc:  # noqa: BLE001
        return {"error": str(exc)}


def machine_info(peer_python, project_python) -> dict:
    info = {"platform": platform.platform(), "python": platform.python_version(),
            "cores": os.cpu_count()}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal"):
                    info["ram_gib"] = round(int(line.split()[1]) / 2**20, 1)
    except OSError:
        pass
    info["worker_versions"] = package_versions(peer_python)
    info["worker_python"] = peer_python
    info["project_versions"] = package_versions(project_python)
    info["project_python"] = project_python
    try:
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "foil_addon"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        info["commit"] = (commit or "none") + (" + uncommitted changes in foil_addon/" if dirty else "")
    except Exception:  # noqa: BLE001
        info["commit"] = "unknown"
    return info
