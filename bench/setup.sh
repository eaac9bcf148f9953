#!/usr/bin/env bash
# Install the benchmark's peers into their own venv (never into the project's .venv).
#
#   bash bench/setup.sh           # everything bench/run.py compares: CGAL, Open3D, PyMeshLab
#   bash bench/setup.sh --quick   # only what `bench/run.py --quick` needs (CGAL): what CI runs
#
# Creates (or reuses) .venv-bench at the repository root, or $BENCH_VENV; its Python is
# $BENCH_BASE_PYTHON (default python3, 3.11 here). Idempotent: a second run only checks.
# Open3D needs the Debian library libusb-1.0-0 to import; it is installed with apt-get when missing
# and we are root, otherwise the script says what to install.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${BENCH_VENV:-$ROOT/.venv-bench}"
BASE_PY="${BENCH_BASE_PYTHON:-python3}"
MODE=full
case "${1:-}" in
  --quick) MODE=quick ;;
  "" ) ;;
  *) echo "usage: bash bench/setup.sh [--quick]" >&2; exit 2 ;;
esac
REQ="$ROOT/bench/requirements.txt"
[ "$MODE" = quick ] && REQ="$ROOT/bench/requirements-quick.txt"

if [ ! -x "$VENV/bin/python" ]; then
  echo "bench/setup.sh: creating $VENV with $("$BASE_PY" --version 2>&1)"
  "$BASE_PY" -m venv "$VENV"
fi
# Keep the venv out of git without touching the repository's .gitignore.
echo '*' > "$VENV/.gitignore"

echo "bench/setup.sh: installing $(basename "$REQ") into $VENV"
"$VENV/bin/python" -m pip install --disable-pip-version-check -q -r "$REQ"
# The core from this tree, editable, without its dependencies (the peers' numpy stays).
"$VENV/bin/python" -m pip install --disable-pip-version-check -q --no-deps -e "$ROOT"

if [ "$MODE" = full ]; then
  if [ "$("$VENV/bin/python" -c "import ctypes.util; print(ctypes.util.find_library('usb-1.0') or '')")" = "" ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
      echo "bench/setup.sh: installing libusb-1.0-0 (Open3D needs it)"
      apt-get update -qq
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 >/dev/null
    else
      echo "bench/setup.sh: WARNING: libusb-1.0-0 is missing and we are not root;" \
           "Open3D will fail to import (apt-get install libusb-1.0-0)" >&2
    fi
  fi
fi

# Report what imports; a peer that does not import is reported by run.py as 'failed: import ...'.
"$VENV/bin/python" - "$MODE" <<'PY'
import importlib, importlib.metadata as md, sys
mods = {"numpy": "numpy", "scipy": "scipy", "cgal": "CGAL.CGAL_Alpha_wrap_3"}
if sys.argv[1] == "full":
    mods.update({"open3d": "open3d", "pymeshlab": "pymeshlab"})
bad = 0
for dist, mod in mods.items():
    try:
        importlib.import_module(mod)
        print(f"  {dist:10s} {md.version(dist):24s} imports")
    except Exception as exc:
        bad += 1
        print(f"  {dist:10s} FAILED to import: {type(exc).__name__}: {exc}")
sys.exit(1 if bad else 0)
PY
if [ "$MODE" = quick ]; then echo "bench/setup.sh: ready. Run: .venv/bin/python bench/run.py --quick"; else echo "bench/setup.sh: ready. Run: .venv/bin/python bench/run.py"; fi
