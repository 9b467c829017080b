#!/usr/bin/env bash
# `make bench`, part 3: label accuracy against the synthetic ground truth, step by step from the
# paper's plain rule to our default, with refined and with raw phone poses; and label speed at
# 1920x1440 on a ~1M-triangle mesh with 5 boxes. Uses the 1000-frame capture of
# bench/integrate.sh (seed 11). Writes bench-out/label.md, which docs/benchmarks.md quotes.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
OUT=${BENCH_OUT:-bench-out}
FRAMES=${BENCH_INTEGRATE_FRAMES:-1000}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
CAP="$OUT/capture-integrate-$FRAMES"
DS="$OUT/dataset-label"
if [ ! -f "$CAP/rgb.mp4" ]; then
  echo "bench: synthesising a $FRAMES-frame 1920x1440 capture (once, several minutes)"
  "$BIN" synth "$CAP" --seed 11 --frames "$FRAMES" -q --force
fi
rm -rf "$DS"
"$BIN" import "$CAP" --out "$DS/refined" -q
"$BIN" import "$CAP" --out "$DS/odometry" -q
"$BIN" import "$CAP" --out "$DS/fine-mesh" -q
R="$DS/refined/$(basename "$CAP")"
O="$DS/odometry/$(basename "$CAP")"
F="$DS/fine-mesh/$(basename "$CAP")"
# Accuracy on the 1 cm mesh the figures were first measured on (the automatic size picks 8.6 mm).
"$BIN" integrate "$R" --voxel-size 0.01 -q
"$BIN" integrate "$O" --skip-mapping --voxel-size 0.01 -q
# Speed: a mesh of about 1M triangles (7 mm voxels).
"$BIN" integrate "$F" --voxel-size 0.007 -q

EVERY=${BENCH_LABEL_EVERY:-4}
score() {  # scene, label options... -> "mask box per-class"
  local scene=$1; shift
  "$BIN" label "$scene" --every "$EVERY" -q "$@"
  "$BIN" eval labels "$scene" --json > "$OUT/label-eval.json"
  python3 - "$OUT/label-eval.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
cls = " | ".join("%.3f / %.3f" % (c["mask_iou_mean"], c["box_iou_mean"]) for c in r["classes"])
print("%.3f | %.3f | %s" % (r["mask_iou_mean"], r["box_iou_mean"], cls))
PY
}
names=$(python3 -c "import json; print(' | '.join(json.load(open('$CAP/ground_truth/synth.json'))['classes']))")
plain=$(score "$R" --ownership box --no-refine --no-support-removal)
support=$(score "$R" --ownership box --no-refine)
boxrule=$(score "$R" --ownership box)
refined=$(score "$R")
check=$(score "$R" --depth-check 0.05)
odo_plain=$(score "$O" --ownership box --no-refine --no-support-removal)
odo=$(score "$O")

# Speed: every frame, default options, on the ~1M-triangle mesh; then without re-fusion.
/usr/bin/time -v -o "$OUT/label.time" "$BIN" label "$F" -q
REPORT="$F/labels/label_report.json"
get() { python3 -c "import json; r=json.load(open('$REPORT')); print($1)"; }
fps=$(get "'%.1f' % r['seconds']['frames_per_second']")
tris=$(get "r['triangles']")
geometry=$(get "'%.1f' % r['seconds']['geometry']")
t_label=$(get "'%.1f' % r['seconds']['thread_seconds_label']")
t_write=$(get "'%.1f' % r['seconds']['thread_seconds_write']")
wall=$(get "'%.1f' % r['seconds']['labels']")
rss=$(awk '/Maximum resident/ {printf "%.0f", $6/1024}' "$OUT/label.time")
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "### Label benchmark ($(date -u +%Y-%m-%d), $(nproc) cores, $cpu)"
  echo
  echo "\`scenelabel synth --seed 11 --frames $FRAMES\` (1920x1440, default noise and drift), imported, integrated,"
  echo "labelled with the capture's loose user boxes (every ${EVERY}th frame), scored by \`scenelabel eval labels\`"
  echo "against the true instance masks. Mean over (frame, object) pairs; per class mask / box IoU."
  echo
  echo "| poses | labels | mask IoU | box IoU | $names |"
  echo "|---|---|---|---|---|---|---|---|---|"
  echo "| refined | every triangle meeting the box (smallest box wins), occlusion-aware | $plain |"
  echo "| refined | + support planes removed | $support |"
  echo "| refined | + each box re-fused at 3 mm (\`--ownership box\`, the first releases' default) | $boxrule |"
  echo "| refined | surface ownership, what each box owns re-fused (**default**) | $refined |"
  echo "| refined | default + depth check 5 cm | $check |"
  echo "| phone odometry (\`integrate --skip-mapping\`) | every triangle meeting the box | $odo_plain |"
  echo "| phone odometry | default | $odo |"
  echo
  echo "Paper (Stray, hand labels): mask IoU 0.86, box IoU 0.86."
  echo
  echo "Speed: \`scenelabel label\` on all $FRAMES frames at 1920x1440, $tris-triangle label mesh (7 mm scene"
  echo "mesh plus the 3 mm boxes), 5 boxes, writing all PNGs and CSVs: **$fps frames/s** ($wall s wall for the frames,"
  echo "plus $geometry s once for support removal and re-fusion). Thread time: $t_label s rendering and deriving"
  echo "labels, $t_write s encoding and writing files. Peak RSS $rss MB. Target: >= 30 frames/s."
} | tee "$OUT/label.md"
