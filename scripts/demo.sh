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
echo "== 6. label: the sample's loose boxes (annotations.json) projected into every frame"
"$BIN" label "$SCENE"
echo "== 7. export: COCO and YOLO"
"$BIN" export "$OUT/dataset" --format coco --out "$OUT/export-coco"
"$BIN" export "$OUT/dataset" --format yolo --out "$OUT/export-yolo"
echo "== 8. preview: the labels drawn over a few frames"
"$BIN" preview "$SCENE" --every 30 --out "$OUT/preview"
echo "== 9. eval labels: mask and box IoU against the sample's ground-truth masks (paper: 0.86 / 0.86)"
"$BIN" eval labels "$SCENE"
echo
echo "Outputs:"
echo "  raw capture     $OUT/capture/sample (rgb.mp4, depth/, confidence/, odometry.csv, ground_truth/)"
echo "  scene folder    $SCENE (color/, depth/, frames.csv, camera_intrinsics.json)"
echo "  reconstruction  $SCENE/scene (trajectory.log, integrated.ply, cloud.ply, integrate_report.json)"
echo "  dataset classes $OUT/dataset/metadata.json"
echo "  labels          $SCENE/labels (instance/, semantic/, bbox_2d/, bbox_3d/, keypoints/, instances.json)"
echo "  COCO            $OUT/export-coco (annotations/instances_train.json, images/train/)"
echo "  YOLO            $OUT/export-yolo (dataset.yaml, images/, labels/)"
echo "  previews        $OUT/preview/*.jpg"
