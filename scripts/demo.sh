#!/usr/bin/env bash
# The main job: every demo scene built in Blender (the bpy module), wrapped end to end, rendered,
# plotted and saved as an animated .blend, then one table. Results go to out/demo/ (or $FOIL_DEMO_OUT).
# Usage: bash scripts/demo.sh [run_all.py options, e.g. --only paper_box --resolution 320x240]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/env.sh"
cd "$ROOT"
OUT="${FOIL_DEMO_OUT:-$ROOT/out/demo}"
status=0
"$FOIL_PY" demo_scenes/run_all.py --out "$OUT" "$@" || status=$?
echo
echo "Demo results are in $OUT/<scene>/: <scene>.blend (open it and press play), iteration_*.png,"
echo "final*.png, contact_sheet.png, contraction.gif, max_displacement.png, mean_nn_distance.png, diagnostics.csv."
if [ "$status" -ne 0 ]; then
  echo "Some scene failed its checks (see the table above and $OUT/summary.md)." >&2
fi
exit "$status"
