#!/usr/bin/env bash
# `make bench`, part 2: integrate on a 1000-frame phone-like synthetic capture (1920x1440 HEVC
# colour, 256x192 depth), with its pose and mesh accuracy against ground truth, and Stray's method
# (Open3D ScalableTSDFVolume at colour resolution) on the same capture's frames in the same run.
# Writes bench-out/integrate.md, which docs/benchmarks.md quotes.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
BASELINE=$(dirname "$BIN")/stray_baseline
OUT=${BENCH_OUT:-bench-out}
FRAMES=${BENCH_INTEGRATE_FRAMES:-1000}
# BENCH_BASELINE_EVERY=N times Stray's method on every N-th frame only (default: all frames).
EVERY=${BENCH_BASELINE_EVERY:-1}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
CAP="$OUT/capture-integrate-$FRAMES"
DS="$OUT/dataset-integrate"
SCENE="$DS/$(basename "$CAP")"

if [ ! -f "$CAP/rgb.mp4" ]; then
  echo "bench: synthesising a $FRAMES-frame 1920x1440 capture (once, several minutes)"
  "$BIN" synth "$CAP" --seed 11 --frames "$FRAMES" -q --force
fi
rm -rf "$DS"
"$BIN" import "$CAP" --out "$DS" -q

peak_rss_mb() { awk '/Maximum resident/ {printf "%.0f", $6/1024}' "$1"; }
wall_s() { awk '/Elapsed \(wall clock\)/ {n=split($8,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; printf "%.2f", s}' "$1"; }

/usr/bin/time -v -o "$OUT/integrate.time" "$BIN" integrate "$SCENE" -q
REPORT="$SCENE/scene/integrate_report.json"
stage() { python3 -c "import json,sys; print('%.2f' % json.load(open('$REPORT'))['seconds']['$1'])"; }
field() { python3 -c "import json,sys; r=json.load(open('$REPORT')); print($1)"; }
EST=$("$BIN" eval trajectory "$SCENE" "$SCENE/ground_truth/frames.csv" --json)
ODO=$("$BIN" eval trajectory "$SCENE/frames.csv" "$SCENE/ground_truth/frames.csv" --json)
MESH=$("$BIN" eval mesh "$SCENE")
jget() { python3 -c "import json,sys; print('%.2f' % (100 * json.loads(sys.argv[1])['$2']))" "$1"; }

# Stray's method at the voxel size integrate chose (from the depth, or as given).
VOXEL=$(field "r['fusion']['voxel_size_m']")
/usr/bin/time -v -o "$OUT/baseline.time" "$BASELINE" "$SCENE" "$OUT/stray-baseline.ply" --every "$EVERY" \
  --voxel-size "$VOXEL" > "$OUT/baseline.json"
BASE_SPF=$(python3 -c "import json; print('%.3f' % json.load(open('$OUT/baseline.json'))['s_per_frame'])")
BASE_N=$(python3 -c "import json; print(json.load(open('$OUT/baseline.json'))['frames'])")
OURS=$(wall_s "$OUT/integrate.time")
if [ "$EVERY" = 1 ]; then BASE_TOTAL=$(wall_s "$OUT/baseline.time"); else BASE_TOTAL=$(echo "$BASE_SPF * $FRAMES" | bc -l); fi
RATIO=$(echo "$BASE_TOTAL / $OURS" | bc -l)
BASE_MESH=$("$BIN" eval mesh "$OUT/stray-baseline.ply" "$SCENE/ground_truth/scene.ply" --scene "$SCENE" | tail -2)
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "### Integrate benchmark ($(date -u +%Y-%m-%d), $(nproc) cores, $cpu)"
  echo
  echo "\`scenelabel synth --seed 11 --frames $FRAMES\` (1920x1440 HEVC, 256x192 depth, default noise and drift),"
  echo "imported, then \`scenelabel integrate <scene>\` with default options (voxel size from the depth: $(python3 -c "print('%.1f' % (1000 * $VOXEL))") mm)."
  echo
  echo "| stage | seconds |"
  echo "|---|---|"
  echo "| load keyframes | $(stage load) |"
  echo "| registration ($(field "len(r['poses']['keyframes'])") keyframes, $(field "len(r['poses']['edges'])") pairs) | $(stage registration) |"
  echo "| pose graph | $(stage pose_graph) |"
  echo "| fusion ($(field "r['frames']['fused']") frames, colour at $(field "'x'.join(map(str, r['fusion']['color_size']))")) | $(stage fusion) |"
  echo "| marching cubes ($(field "r['mesh']['triangles']") triangles) | $(stage mesh) |"
  echo "| write | $(stage write) |"
  echo "| **total wall (process)** | **$OURS** |"
  echo
  echo "Peak RSS $(peak_rss_mb "$OUT/integrate.time") MB (target <= 4096). Target: <= 60 s."
  echo
  echo "Poses: ATE $(jget "$EST" ate_rmse_m) cm in the scene frame (raw odometry: $(jget "$ODO" ate_rmse_m) cm);"
  echo "after a rigid fit $(jget "$EST" ate_rigid_rmse_m) cm (odometry $(jget "$ODO" ate_rigid_rmse_m) cm);"
  echo "$(field "r['poses']['loop_closures']['accepted']") loop closures accepted, $(field "r['poses']['loop_closures']['rejected']") rejected."
  echo
  echo "Mesh (\`scenelabel eval mesh\`):"
  echo
  echo '```'
  echo "$MESH"
  echo '```'
  echo
  echo "Stray's method (\`bench/stray_baseline.cc\`: Open3D ScalableTSDFVolume, depth upsampled to 1920x1440 by nearest"
  echo "neighbour, our refined poses, the same voxel ($(python3 -c "print('%.1f' % (1000 * $VOXEL))") mm), truncation and depth range), $BASE_N frames (every ${EVERY}. of the"
  echo "same capture): $BASE_SPF s per frame, peak RSS $(peak_rss_mb "$OUT/baseline.time") MB."
  printf "For all %d frames: %.1f s, **%.1fx** our wall time, although it estimates no poses.\n" "$FRAMES" "$BASE_TOTAL" "$RATIO"
  echo
  echo "Its mesh against the same ground truth:"
  echo
  echo '```'
  echo "$BASE_MESH"
  echo '```'
} | tee "$OUT/integrate.md"
