#!/usr/bin/env bash
# Fuzzes every parser of user files (tests/fuzz/fuzz_parsers.h) with libFuzzer for a set time
# each, two at a time (the machine's cores). Seeds: tests/fuzz/seeds/<parser>/ (copied, so the
# repository's files are never touched) plus tests/fuzz/regressions/<parser>/. A crash, a
# sanitizer report or an exception other than InputError fails the run; the input is kept in
# build-fuzz/crashes/<parser>/ — add it to tests/fuzz/regressions/<parser>/ once fixed.
#   scripts/fuzz.sh [seconds per target, default 60] [parser ...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
BUILD=${FUZZ_BUILD:-build-fuzz}
JOBS=${JOBS:-$(nproc)}
if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSCENELABEL_FUZZ=ON -DSCENELABEL_BUILD_TESTS=OFF > /tmp/scenelabel-fuzz-configure.log 2>&1 ||
    { cat /tmp/scenelabel-fuzz-configure.log; exit 1; }
fi
cmake --build "$BUILD" -j "$JOBS" --target fuzz_targets
PARSERS=("$@")
if [ ${#PARSERS[@]} -eq 0 ]; then
  PARSERS=(annotations metadata frames_csv odometry_csv tum trajectory_log intrinsics camera_matrix npy label_csv
    sunrgbd_calib sunrgbd_label)
fi
run_one() {
  local parser=$1 corpus="$BUILD/corpus/$1" crashes="$BUILD/crashes/$1"
  mkdir -p "$corpus" "$crashes"
  cp -n tests/fuzz/seeds/"$parser"/* "$corpus"/ 2>/dev/null || true
  cp -n tests/fuzz/regressions/"$parser"/* "$corpus"/ 2>/dev/null || true
  if "$BUILD/bin/fuzz_$parser" -max_total_time="$SECONDS_EACH" -max_len=4096 -timeout=10 \
      -rss_limit_mb=2048 -artifact_prefix="$crashes/" -print_final_stats=1 "$corpus" \
      > "$BUILD/fuzz_$parser.log" 2>&1; then
    echo "fuzz $parser: ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$BUILD/fuzz_$parser.log" | grep -o '[0-9]*$') runs in ${SECONDS_EACH} s)"
  else
    echo "fuzz $parser: FAILED, input kept in $crashes/ (log: $BUILD/fuzz_$parser.log)"
    grep -m5 -E 'ERROR|runtime error|terminate|SUMMARY' "$BUILD/fuzz_$parser.log" || tail -20 "$BUILD/fuzz_$parser.log"
    return 1
  fi
}
failed=0
pids=()
for parser in "${PARSERS[@]}"; do
  run_one "$parser" & pids+=($!)
  if [ ${#pids[@]} -ge "$JOBS" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
exit $failed
