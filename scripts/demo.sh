#!/usr/bin/env bash
# `make demo`: the whole pipeline on the built-in sample scene (a synthetic capture with ground
# truth), printing where the outputs are.
set -euo pipefail
BIN=${1:-build/bin/scenelabel}
OUT=${2:-demo-out}
FRAMES=${DEMO_FRAMES:-150}

rm -rf "$OUT"
mkdir -p "$OUT"
SCENE="$OUT/dataset/sample"
echo "== 1. synth: a Stray Scanner capture of a room with 5 objects ($FRAMES frames, 1920x1440 HEVC)"
"$BIN" synth "$OUT/capture/sample" --seed 1 --frames "$FRAMES"
echo "== 2. import: capture -> scene folder"
"$BIN" import "$OUT/capture/sample" --out "$OUT/dataset"
echo "== 3. integrate: refine the phone odometry, fuse a TSDF, mesh it"
"$BIN" integrate "$SCENE"
echo "== 4. check"
"$BIN" check "$SCENE"
echo "== 5. eval: the refined poses and the mesh against the sample's ground truth"
echo "-- raw phone odometry (frames.csv):"
"$BIN" eval trajectory "$SCENE/frames.csv" "$SCENE/ground_truth/frames.csv"
echo "-- after integrate (scene/trajectory.log):"
"$BIN" eval trajectory "$SCENE" "$SCENE/ground_truth/frames.csv"
"$BIN" eval mesh "$SCENE"
echo
echo "Outputs:"
echo "  raw capture     $OUT/capture/sample (rgb.mp4, depth/, confidence/, odometry.csv, ground_truth/)"
echo "  scene folder    $SCENE (color/, depth/, frames.csv, camera_intrinsics.json)"
echo "  reconstruction  $SCENE/scene (trajectory.log, integrated.ply, cloud.ply, integrate_report.json)"
echo "  dataset classes $OUT/dataset/metadata.json"
