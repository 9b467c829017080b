#!/usr/bin/env bash
# `make bench`, label accuracy on the clutter benchmark (issue 11): `synth --preset clutter` scenes
# through the whole pipeline (import -> integrate -> label -> eval labels), and the paper's plain
# method on the same poses, printed as the paper's Table I per category.
#
#   bench/label_accuracy.sh [scenelabel] [dev|test|all]
#
# Seeds: dev 1000-1007 and 1010 (tune on these; 1010, a second stacked scene, was added to
# find the cause of a test seed's stacked-scene loss), test 2000-2007 (report only; never
# tuned on). Eight consecutive seeds go through all seven layouts (touching, side-by-side,
# stacked, table, shelf, container, wall). Per seed, four runs on one capture:
#   ours, refined poses   integrate (default), label (default)
#   paper, refined poses  stray_baseline --depth-resolution on those poses (Open3D ScalableTSDF,
#                         1 cm voxels, 4 cm truncation, high-confidence depth at 256x192),
#                         label --mesh <it> --paper-rule, eval labels --amodal-boxes
#   ours, true poses      the scene with ground_truth/frames.csv as its poses,
#                         integrate --skip-mapping, label (default)
#   paper, true poses     stray_baseline on the true poses, as above
# Env: BENCH_OUT (bench-out), BENCH_CLUTTER_FRAMES (200), BENCH_CLUTTER_EVERY (label every n-th
# frame, 2), BENCH_CLUTTER_SEEDS (overrides the seed list). Writes
# $BENCH_OUT/clutter/<set>.md (quoted by docs/benchmarks.md) and per-run eval JSON files.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
SET=${2:-all}
BASELINE=$(dirname "$BIN")/stray_baseline
OUT=${BENCH_OUT:-bench-out}/clutter
FRAMES=${BENCH_CLUTTER_FRAMES:-200}
EVERY=${BENCH_CLUTTER_EVERY:-2}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
DEV="1000 1001 1002 1003 1004 1005 1006 1007 1010"
TEST="2000 2001 2002 2003 2004 2005 2006 2007"

run_seed() {  # seed -> $OUT/s<seed>/{ours-refined,paper-refined,ours-true,paper-true}.json
  local seed=$1 dir="$OUT/s$1"
  local cap="$dir/capture" scene="$dir/ds/capture" truth="$dir/true/capture"
  if [ -f "$dir/done" ]; then return; fi
  rm -rf "$dir"
  mkdir -p "$dir"
  local t0=$SECONDS
  "$BIN" synth "$cap" --preset clutter --seed "$seed" --frames "$FRAMES" -q
  local t_synth=$((SECONDS - t0))
  "$BIN" import "$cap" --out "$dir/ds" -q
  t0=$SECONDS
  # Pinned at 1 cm, the mesh these figures were first measured on (the automatic size picks
  # 9.5 mm on these scenes), so that runs before and after compare.
  "$BIN" integrate "$scene" --voxel-size 0.01 -q
  local t_integrate=$((SECONDS - t0))
  "$BIN" eval trajectory "$scene" "$scene/ground_truth/frames.csv" --json > "$dir/trajectory.json"
  t0=$SECONDS
  "$BIN" label "$scene" --every "$EVERY" -q
  local t_label=$((SECONDS - t0))
  "$BIN" eval labels "$scene" --json > "$dir/ours-refined.json"
  "$BASELINE" "$scene" "$dir/paper-refined.ply" --depth-resolution > /dev/null
  "$BIN" label "$scene" --every "$EVERY" --mesh "$dir/paper-refined.ply" --paper-rule -q
  "$BIN" eval labels "$scene" --amodal-boxes --json > "$dir/paper-refined.json"
  # The same scene with the true poses: frames.csv replaced (hard links elsewhere: the colour and
  # depth frames are not copied), scene/ re-fused with those poses as they are.
  mkdir -p "$dir/true"
  cp "$dir/ds/metadata.json" "$dir/true/metadata.json"
  cp -al "$scene" "$truth"
  rm -rf "$truth/scene" "$truth/labels" "$truth/frames.csv"
  cp "$truth/ground_truth/frames.csv" "$truth/frames.csv"
  "$BIN" integrate "$truth" --skip-mapping --voxel-size 0.01 -q
  "$BIN" label "$truth" --every "$EVERY" -q
  "$BIN" eval labels "$truth" --json > "$dir/ours-true.json"
  "$BASELINE" "$truth" "$dir/paper-true.ply" --depth-resolution > /dev/null
  "$BIN" label "$truth" --every "$EVERY" --mesh "$dir/paper-true.ply" --paper-rule -q
  "$BIN" eval labels "$truth" --amodal-boxes --json > "$dir/paper-true.json"
  echo "{\"synth_s\": $t_synth, \"integrate_s\": $t_integrate, \"label_s\": $t_label}" \
    > "$dir/seconds.json"
  touch "$dir/done"
}

report() {  # set name, seeds... -> $OUT/<set>.md
  local name=$1; shift
  python3 - "$OUT" "$name" "$FRAMES" "$EVERY" "$@" <<'PY' | tee "$OUT/$name.md"
import json, os, sys
out, name, frames, every, seeds = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
runs = [("ours-refined", "scenelabel (default), its refined poses"),
        ("paper-refined", "paper's plain method, the same refined poses"),
        ("ours-true", "scenelabel (default), true poses"),
        ("paper-true", "paper's plain method, true poses")]
names = ["barrier", "shoe", "pillow", "scooter", "box", "food_item", "pole", "bottle"]
def pooled(run):
    acc = {}
    for s in seeds:
        r = json.load(open(os.path.join(out, "s" + s, run + ".json")))
        for c in r["classes"] + [dict(c, name="all") for c in r["classes"]]:
            a = acc.setdefault(c["name"], [0, 0.0, 0.0])
            a[0] += c["samples"]; a[1] += c["mask_iou_mean"] * c["samples"]
            a[2] += c["box_iou_mean"] * c["samples"]
    return {k: (v[0], v[1] / max(v[0], 1), v[2] / max(v[0], 1)) for k, v in acc.items()}
table = {run: pooled(run) for run, _ in runs}
print("### Clutter benchmark, %s seeds %s" % (name, ", ".join(seeds)))
print()
print("`synth --preset clutter`, %s frames at 1920x1440 per seed, every %s-th frame labelled and" % (frames, every))
print("scored by `eval labels` against the true instance masks; mean over object-frames per")
print("category, mask IoU / box IoU. The paper's method scores its amodal 2D boxes (its rule).")
print()
print("| run | " + " | ".join(names) + " | **all** |")
print("|---" * (len(names) + 2) + "|")
for run, label in runs:
    t = table[run]
    cells = ["%.3f / %.3f" % t[n][1:] if n in t else "–" for n in names + ["all"]]
    print("| %s | %s |" % (label, " | ".join(cells)))
print()
samples = table["ours-refined"].get("all", (0,))[0]
print("Object-frames: %d. Paper (Stray, hand labels, real scenes): mask 0.86, box 0.86." % samples)
ate = [json.load(open(os.path.join(out, "s" + s, "trajectory.json"))) for s in seeds]
print()
print("Refined poses, ATE RMSE per seed (cm, scene frame, no alignment): " +
      ", ".join("%s: %.2f" % (s, 100 * a["ate_rmse_m"]) for s, a in zip(seeds, ate)))
layouts = [json.load(open(os.path.join(out, "s" + s, "capture", "ground_truth", "synth.json")))["layout"] for s in seeds]
print()
print("Layouts: " + ", ".join("%s %s" % (s, l) for s, l in zip(seeds, layouts)))
o, pt, ot = table["ours-refined"], table["paper-true"], table["ours-true"]
checks = [("mean mask IoU >= 0.90 (refined poses)", o["all"][1] >= 0.90),
          ("mean box IoU >= 0.93 (refined poses)", o["all"][2] >= 0.93),
          ("every category mask IoU >= 0.80 (refined poses)", all(o[n][1] >= 0.80 for n in names if n in o)),
          ("true poses: every category mask >= the paper's", all(ot[n][1] >= pt[n][1] for n in names if n in ot and n in pt))]
print()
for text, ok in checks:
    print("- %s: %s" % (text, "**yes**" if ok else "no"))
secs = [json.load(open(os.path.join(out, "s" + s, "seconds.json"))) for s in seeds]
print()
print("Seconds per seed (mean): synth %.0f, integrate %.0f, label %.0f." % tuple(
    sum(x[k] for x in secs) / len(secs) for k in ("synth_s", "integrate_s", "label_s")))
PY
}

start=$SECONDS
case "$SET" in
  dev) sets=(dev) ;;
  test) sets=(test) ;;
  all) sets=(dev test) ;;
  *) echo "usage: $0 [scenelabel] [dev|test|all]" >&2; exit 2 ;;
esac
for s in "${sets[@]}"; do
  if [ -n "${BENCH_CLUTTER_SEEDS:-}" ]; then seeds=$BENCH_CLUTTER_SEEDS
  elif [ "$s" = dev ]; then seeds=$DEV; else seeds=$TEST; fi
  for seed in $seeds; do
    echo "bench: clutter seed $seed ($s)"
    run_seed "$seed"
  done
  # shellcheck disable=SC2086
  report "$s" $seeds
done
echo "bench: clutter benchmark in $((SECONDS - start)) s on $(nproc) cores"
