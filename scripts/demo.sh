#!/usr/bin/env bash
# `make demo`: the whole pipeline on the built-in sample scene (a synthetic capture with ground
# truth), printing where the outputs are.
set -euo pipefail
BIN=${1:-build/bin/scenelabel}
OUT=${2:-demo-out}
FRAMES=${DEMO_FRAMES:-150}

rm -rf "$OUT"
mkdir -p "$OUT"
echo "== 1. synth: a Stray Scanner capture of a room with 5 objects ($FRAMES frames, 1920x1440 HEVC)"
"$BIN" synth "$OUT/capture/sample" --seed 1 --frames "$FRAMES"
echo "== 2. import: capture -> scene folder"
"$BIN" import "$OUT/capture/sample" --out "$OUT/dataset"
echo "== 3. check"
"$BIN" check "$OUT/dataset/sample"
echo
echo "Outputs:"
echo "  raw capture     $OUT/capture/sample (rgb.mp4, depth/, confidence/, odometry.csv, ground_truth/)"
echo "  scene folder    $OUT/dataset/sample (color/, depth/, frames.csv, camera_intrinsics.json)"
echo "  dataset classes $OUT/dataset/metadata.json"
