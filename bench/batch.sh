#!/usr/bin/env bash
# `make bench`, part 5: `scenelabel batch` over 12 small synth captures (60 frames, 320x240),
# with the local engine and with the Slurm engine on the one-node cluster of
# scripts/slurm-local.sh (root only; skipped otherwise). Checks that both give byte-identical
# labels and exports (reports aside) and writes the wall times, the rerun time and the Slurm
# overhead per task to bench-out/batch.md, which docs/benchmarks.md quotes.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
OUT=${BENCH_OUT:-bench-out}
N=${BENCH_BATCH_SCENES:-12}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
CAPS="$OUT/batch-captures"
mkdir -p "$CAPS"
for i in $(seq 1 "$N"); do
  [ -f "$CAPS/c$i/rgb.mp4" ] || "$BIN" synth "$CAPS/c$i" --seed "$((100 + i))" --frames 60 \
    --width 320 --height 240 -q --force
done
now() { date +%s.%N; }
rm -rf "$OUT/batch-local" "$OUT/batch-slurm"
t0=$(now)
"$BIN" batch "$CAPS"/c* --out "$OUT/batch-local" -q > "$OUT/batch-local.log" 2>&1
t1=$(now)
"$BIN" batch --out "$OUT/batch-local" -q > /dev/null 2>&1
t2=$(now)
local_s=$(echo "$t1 - $t0" | bc)
rerun_s=$(echo "$t2 - $t1" | bc)
tasks=$(( 3 * N + 1 ))
task_s=$(cat "$OUT"/batch-local/*/.stamps/*.json "$OUT/batch-local/.batch/export.stamp.json" |
  awk -F': ' '/"seconds"/ {gsub(",", "", $2); s += $2} END {printf "%.1f", s}')
{
  echo "| engine | scenes | tasks | wall | sum of task times | rerun (nothing to do) |"
  echo "|---|---|---|---|---|---|"
  printf "| local | %d | %d | %.1f s | %.1f s | %.2f s |\n" "$N" "$tasks" "$local_s" "$task_s" "$rerun_s"
} > "$OUT/batch.md"
if [ "$(id -u)" -eq 0 ] && command -v slurmctld > /dev/null; then
  eval "$(SLURM_LOCAL_DIR="$OUT/slurm" bash scripts/slurm-local.sh start)"
  trap 'SLURM_LOCAL_DIR="$OUT/slurm" bash scripts/slurm-local.sh stop' EXIT
  t0=$(now)
  "$BIN" batch "$CAPS"/c* --out "$OUT/batch-slurm" --engine slurm --wait -q > "$OUT/batch-slurm.log" 2>&1
  t1=$(now)
  slurm_s=$(echo "$t1 - $t0" | bc)
  stask_s=$(cat "$OUT"/batch-slurm/*/.stamps/*.json "$OUT/batch-slurm/.batch/export.stamp.json" |
    awk -F': ' '/"seconds"/ {gsub(",", "", $2); s += $2} END {printf "%.1f", s}')
  differ=0
  for i in $(seq 1 "$N"); do
    d=$(diff -rq -x '*_report.json' "$OUT/batch-local/c$i/labels" "$OUT/batch-slurm/c$i/labels" | wc -l)
    differ=$((differ + d))
  done
  d=$(diff -rq -x '*_report.json' "$OUT/batch-local/export" "$OUT/batch-slurm/export" | wc -l)
  differ=$((differ + d))
  overhead=$(echo "($slurm_s - $local_s) / $tasks" | bc -l)
  printf "| slurm (one node) | %d | %d | %.1f s (%.2fx local) | %.1f s | - |\n" "$N" "$tasks" \
    "$slurm_s" "$(echo "$slurm_s / $local_s" | bc -l)" "$stask_s" >> "$OUT/batch.md"
  {
    echo
    printf "Files that differ between the engines (labels and export, reports aside): %d. " "$differ"
    printf "Scheduling overhead per task (Slurm wall minus local wall, over %d tasks): %.2f s.\n" \
      "$tasks" "$overhead"
  } >> "$OUT/batch.md"
fi
cat "$OUT/batch.md"
