#!/usr/bin/env bash
# `make bench`, the thin-part benchmark (issue 11, acceptance 3): one bare pole of 1.5 cm diameter
# and 1 m (`synth --preset clutter --layout thin-pole`), the camera walking around it at 1.5 m,
# 1920x1440 colour and 256x192 depth, labelled with the true poses (integrate --skip-mapping) and
# scored by `eval labels` against the true instance masks. The paper's plain method runs on the
# same poses (stray_baseline --depth-resolution, label --paper-rule, amodal boxes).
#
#   bench/label_thin.sh [scenelabel] [dev|test|all]
#
# Seeds: dev 3000 (tune on it), test 3001 3002 (report only). Env: BENCH_OUT (bench-out),
# BENCH_THIN_FRAMES (200), BENCH_THIN_EVERY (2), BENCH_THIN_LABEL_ARGS (extra label options, for
# trying a step). Writes $BENCH_OUT/thin/<set>.md.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
SET=${2:-all}
BASELINE=$(dirname "$BIN")/stray_baseline
OUT=${BENCH_OUT:-bench-out}/thin
FRAMES=${BENCH_THIN_FRAMES:-200}
EVERY=${BENCH_THIN_EVERY:-2}
read -r -a EXTRA <<< "${BENCH_THIN_LABEL_ARGS:-}"
mkdir -p "$OUT"
OUT=$(realpath "$OUT")

capture_seed() {  # seed -> $OUT/s<seed>/true/capture, a scene with the true poses, integrated
  local seed=$1 dir="$OUT/s$1"
  if [ -f "$dir/integrated" ]; then return; fi
  rm -rf "$dir"
  mkdir -p "$dir"
  "$BIN" synth "$dir/capture" --preset clutter --layout thin-pole --seed "$seed" \
    --frames "$FRAMES" -q
  "$BIN" import "$dir/capture" --out "$dir/true" -q
  local scene="$dir/true/capture"
  rm -rf "$scene/scene" "$scene/frames.csv"
  cp "$scene/ground_truth/frames.csv" "$scene/frames.csv"
  "$BIN" integrate "$scene" --skip-mapping --voxel-size 0.01 -q
  "$BASELINE" "$scene" "$dir/paper.ply" --depth-resolution > /dev/null
  touch "$dir/integrated"
}

label_seed() {  # seed -> $OUT/s<seed>/{ours,paper}.json
  local dir="$OUT/s$1" scene="$OUT/s$1/true/capture"
  "$BIN" label "$scene" --every "$EVERY" -q "${EXTRA[@]}"
  "$BIN" eval labels "$scene" --json > "$dir/ours.json"
  cp "$scene/labels/label_report.json" "$dir/ours-label-report.json"
  "$BIN" label "$scene" --every "$EVERY" --mesh "$dir/paper.ply" --paper-rule -q
  "$BIN" eval labels "$scene" --amodal-boxes --json > "$dir/paper.json"
}

report() {  # set name, seeds... -> $OUT/<set>.md
  local name=$1; shift
  python3 - "$OUT" "$name" "$FRAMES" "$EVERY" "${BENCH_THIN_LABEL_ARGS:-}" "$@" <<'PY' | tee "$OUT/$name.md"
import json, os, sys
out, name, frames, every, extra, seeds = sys.argv[1:6] + [sys.argv[6:]]
def pole(run, s):
    r = json.load(open(os.path.join(out, "s" + s, run + ".json")))
    c = [c for c in r["classes"] if c["name"] == "pole"][0]
    return c["samples"], c["mask_iou_mean"], c["box_iou_mean"]
print("### Thin-part benchmark, %s seeds %s" % (name, ", ".join(seeds)))
print()
print("One bare 1.5 cm pole, 1 m tall, seen from 1.5 m at 1920x1440 (%s frames per seed, every" % frames)
print("%s-th labelled), true poses; pole mask IoU / box IoU per seed." % every)
if extra:
    print("Extra label options: `%s`." % extra)
print()
print("| run | " + " | ".join(seeds) + " | mean |")
print("|---" * (len(seeds) + 2) + "|")
for run, label in (("ours", "scenelabel (default)"), ("paper", "paper's plain method")):
    rows = [pole(run, s) for s in seeds]
    n = sum(r[0] for r in rows)
    mask = sum(r[0] * r[1] for r in rows) / n
    box = sum(r[0] * r[2] for r in rows) / n
    print("| %s | %s | **%.3f / %.3f** |" % (
        label, " | ".join("%.3f / %.3f" % r[1:] for r in rows), mask, box))
    if run == "ours":
        ours_mask = mask
print()
print("- pole mask IoU >= 0.85 (true poses): %s" % ("**yes**" if ours_mask >= 0.85 else "no"))
PY
}

case "$SET" in
  dev) sets=(dev) ;;
  test) sets=(test) ;;
  all) sets=(dev test) ;;
  *) echo "usage: $0 [scenelabel] [dev|test|all]" >&2; exit 2 ;;
esac
start=$SECONDS
for s in "${sets[@]}"; do
  if [ "$s" = dev ]; then seeds="3000"; else seeds="3001 3002"; fi
  for seed in $seeds; do
    echo "bench: thin pole seed $seed ($s)"
    capture_seed "$seed"
    label_seed "$seed"
  done
  # shellcheck disable=SC2086
  report "$s" $seeds
done
echo "bench: thin-part benchmark in $((SECONDS - start)) s on $(nproc) cores"
