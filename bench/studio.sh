#!/usr/bin/env bash
# `make bench`, part 4: the studio. One-click fit accuracy (3D IoU per object shape) on integrated
# synthetic scenes and on the clutter benchmark's test seeds; frame time on a ~1M-triangle mesh and load time of a ~2M-triangle mesh under
# Xvfb (Mesa llvmpipe). Uses the scenes of bench/label.sh. Writes bench-out/studio.md.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
FIT=$(dirname "$BIN")/studio_fit
OUT=$(realpath "${BENCH_OUT:-bench-out}")
LABEL_DS="$OUT/dataset-label"
[ -d "$LABEL_DS/refined" ] || { echo "bench/studio.sh: run bench/label.sh first" >&2; exit 1; }
SCENES=("$LABEL_DS/refined/capture-integrate-1000")
for seed in 21 5; do
  CAP="$OUT/capture-studio-$seed"
  if [ ! -f "$CAP/rgb.mp4" ]; then "$BIN" synth "$CAP" --seed $seed --frames 200 -q --force; fi
  rm -rf "$OUT/dataset-studio-$seed"
  "$BIN" import "$CAP" --out "$OUT/dataset-studio-$seed" -q
  "$BIN" integrate "$OUT/dataset-studio-$seed" --voxel-size 0.01 -q
  SCENES+=("$OUT/dataset-studio-$seed/capture-studio-$seed")
done
FIT_TABLE=$("$FIT" "${SCENES[@]}")
# The clutter benchmark's test seeds (bench/label_accuracy.sh), on their true-pose scenes (the
# frame the true boxes are in): one fit per object from a capture camera that sees its middle.
CLUTTER=()
for seed in 2000 2001 2002 2003 2004 2005 2006 2007; do
  s="$OUT/clutter/s$seed/true/capture"
  [ -f "$s/scene/integrated.ply" ] && CLUTTER+=("$s")
done
CLUTTER_TABLE="(run bench/label_accuracy.sh test first)"
PROPOSAL_TABLE=""
if [ ${#CLUTTER[@]} -gt 0 ]; then
  CLUTTER_TABLE=$("$FIT" "${CLUTTER[@]}" 2>/dev/null)
  PROPOSAL_TABLE=$("$(dirname "$BIN")/proposals" "${CLUTTER[@]}")
fi

# Real data with hand-made boxes: the SUN RGB-D frames of ../shared/data, each a single-view
# scene without gravity (the fit's up estimated from the support planes), fused to 8 m.
SUN_SRC="$(dirname "$0")/../../shared/data/real/sunrgbd-mmdet3d-4frames"
SUN_TABLE="(no SUN RGB-D frames in ../shared/data)"
SUN_UP=""
if [ -d "$SUN_SRC/calib" ]; then
  SUN_DS="$OUT/dataset-sunrgbd"
  rm -rf "$SUN_DS"
  SUN=()
  for calib in "$SUN_SRC"/calib/*.txt; do
    frame=$(basename "$calib" .txt)
    "$BIN" import "$SUN_SRC" --out "$SUN_DS" --frame "$frame" -q
    scene="$SUN_DS/$(basename "$(realpath "$SUN_SRC")")-$frame"
    "$BIN" integrate "$scene" --max-depth 8 -q
    SUN+=("$scene")
  done
  SUN_TABLE=$("$FIT" "${SUN[@]}" 2>/dev/null)
  SUN_UP=$(python3 - "${SUN[@]}" <<'PY'
import json, math, os, sys
for s in sys.argv[1:]:
    t = json.load(open(f"{s}/ground_truth/up.json"))["up"]
    p = f"{s}/scene/up.json"
    if not os.path.exists(p):
        print(f"- {os.path.basename(s)}: no support plane found, up is the camera's"); continue
    u = json.load(open(p))["up"]
    d = max(-1.0, min(1.0, sum(a * b for a, b in zip(t, u))))
    print(f"- {os.path.basename(s)}: up {math.degrees(math.acos(d)):.1f} deg from Rtilt's")
PY
)
fi

# Frame time: the ~1M-triangle mesh of the label benchmark, 200 frames without vsync.
FRAMES=$(xvfb-run -a -s "-screen 0 1280x800x24" "$BIN" studio "$LABEL_DS/fine-mesh/capture-integrate-1000" --report-frames 200 2>&1 | grep "ms per frame")
# Load time: a ~2M-triangle mesh (the same capture fused at 4.8 mm).
BIG="$OUT/dataset-studio-2m"
if [ ! -f "$BIG/capture-integrate-1000/scene/integrated.ply" ]; then
  rm -rf "$BIG"
  "$BIN" import "$OUT/capture-integrate-1000" --out "$BIG" -q
  "$BIN" integrate "$BIG" --voxel-size 0.0048 -q
fi
LOAD=$(xvfb-run -a -s "-screen 0 1280x800x24" "$BIN" studio "$BIG/capture-integrate-1000" --screenshot "$OUT/studio-2m.png" 2>&1 | grep "opened")
GL=$(xvfb-run -a -s "-screen 0 1280x800x24" glxinfo -B 2>/dev/null | grep -E "OpenGL renderer|core profile version" | tr '\n' ';' || true)
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "### Studio benchmark ($(date -u +%Y-%m-%d), $(nproc) cores, $cpu)"
  echo
  echo "One-click fit: per object, one click from a camera position of"
  echo "the capture that sees the object, aimed at its middle (or the nearest point of the box a camera sees on it); 3D IoU of the fitted box against the true"
  echo "box. Scenes: synth seed 11 (1000 frames), 21 and 5 (200 frames), integrated with default options."
  echo
  echo "$FIT_TABLE"
  echo
  echo "Target: >= 0.7 for boxy and rounded objects."
  echo
  echo "Clutter benchmark, test seeds 2000-2007 (true poses), aimed at the middle of each true box (or the nearest"
  echo "point of the box a camera sees on the object): target mean >= 0.75, every category >= 0.6."
  echo
  echo "$CLUTTER_TABLE"
  echo
  echo "Proposals on the same scenes (recall at 3D IoU >= 0.5; target recall >= 0.9, precision >= 0.7, class >= 0.8):"
  echo
  echo "$PROPOSAL_TABLE"
  echo
  echo "SUN RGB-D frames (real, single views, hand-made boxes), one click per box aimed at its middle:"
  echo
  echo "$SUN_TABLE"
  echo
  echo "$SUN_UP"
  echo
  echo "Under Xvfb (${GL:-Mesa llvmpipe}), 1280x800 window:"
  echo
  echo "- frame time: \`${FRAMES#studio: }\`"
  echo "- load: \`${LOAD#studio: }\`"
} | tee "$OUT/studio.md"
