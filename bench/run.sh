#!/usr/bin/env bash
# `make bench`: import throughput against ffmpeg on the same machine in the same run.
# Writes bench-out/import.md, which docs/benchmarks.md quotes.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
OUT=${BENCH_OUT:-bench-out}
FRAMES=${BENCH_FRAMES:-300}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
CAP="$OUT/capture-$FRAMES"

if [ ! -f "$CAP/rgb.mp4" ]; then
  echo "bench: synthesising a $FRAMES-frame 1920x1440 capture (once)"
  "$BIN" synth "$CAP" --seed 7 --frames "$FRAMES" -q --force
fi

peak_rss_mb() { awk '/Maximum resident/ {printf "%.0f", $6/1024}' "$1"; }

run_import() {
  rm -rf "$OUT/dataset"
  /usr/bin/time -v -o "$OUT/import.time" "$BIN" import "$CAP" --out "$OUT/dataset" -q
}
run_ffmpeg() {
  rm -rf "$OUT/ffmpeg" && mkdir -p "$OUT/ffmpeg"
  /usr/bin/time -v -o "$OUT/ffmpeg.time" ffmpeg -v error -i "$CAP/rgb.mp4" -q:v 2 "$OUT/ffmpeg/%06d.jpg"
}
seconds() { local s=$(date +%s.%N); "$@"; echo "$(date +%s.%N) - $s" | bc -l; }

# Alternate the two, three times each, and keep the best of each (least disturbed) run.
best_import=1000000; best_ffmpeg=1000000
for round in 1 2 3; do
  t=$(seconds run_import); best_import=$(echo "if ($t < $best_import) $t else $best_import" | bc -l)
  t=$(seconds run_ffmpeg); best_ffmpeg=$(echo "if ($t < $best_ffmpeg) $t else $best_ffmpeg" | bc -l)
done
fps_import=$(echo "$FRAMES / $best_import" | bc -l)
fps_ffmpeg=$(echo "$FRAMES / $best_ffmpeg" | bc -l)
ratio=$(echo "$fps_import / $fps_ffmpeg" | bc -l)
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "### Import benchmark ($(date -u +%Y-%m-%d), $(nproc) cores, $cpu)"
  echo
  echo "$FRAMES-frame 1920x1440 HEVC synthetic capture (256x192 depth + confidence), best of 3."
  echo
  echo "| run | wall s | frames/s | peak RSS MB |"
  echo "|---|---|---|---|"
  printf "| scenelabel import (HEVC decode + JPEG q90 + depth filter) | %.2f | %.1f | %s |\n" "$best_import" "$fps_import" "$(peak_rss_mb "$OUT/import.time")"
  printf "| ffmpeg -i rgb.mp4 -q:v 2 color/%%06d.jpg | %.2f | %.1f | %s |\n" "$best_ffmpeg" "$fps_ffmpeg" "$(peak_rss_mb "$OUT/ffmpeg.time")"
  echo
  printf "Ratio scenelabel / ffmpeg throughput: **%.2fx** (target >= 0.9x)\n" "$ratio"
} | tee "$OUT/import.md"
