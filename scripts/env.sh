#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment in .venv and install requirements.txt.
# Sourced by scripts/test.sh and scripts/demo.sh; needs only Python 3.11 and pip.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
VENV="$ROOT/.venv"
if [ ! -x "$VENV/bin/python" ]; then
  echo "Creating virtual environment in $VENV"
  "$PYTHON" -m venv "$VENV"
fi
stamp="$VENV/.requirements.sha"
want="$(sha256sum "$ROOT/requirements.txt" | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "Installing requirements (bpy is a ~370 MB download the first time)"
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  "$VENV/bin/python" -m pip install --quiet -r "$ROOT/requirements.txt"
  echo "$want" > "$stamp"
fi
# The project itself, editable (foil_addon and foil_testkit importable from anywhere).
# (asked from / : from the root, "python -c" would find the tree's packages without the install)
installed="$(cd / && "$VENV/bin/python" -c "import foil_testkit, foil_addon, os; print(os.path.dirname(os.path.dirname(foil_addon.__file__)))" 2>/dev/null || true)"
if [ "$installed" != "$ROOT" ]; then
  "$VENV/bin/python" -m pip install --quiet --no-deps -e "$ROOT"
fi
export FOIL_PY="$VENV/bin/python"
