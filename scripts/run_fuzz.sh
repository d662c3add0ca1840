#!/usr/bin/env bash
# libFuzzer runs of the parsers (tests/fuzz/, docs/reliability_ci.md): builds the fuzz targets in
# the clang ASan+UBSan build that scripts/run_asan.sh uses (build-asan, scripts/asan_build.sh)
# and runs each for a bounded time on a copy of its committed seed corpus
# (tests/fuzz/corpus/<target>/, left unchanged) with its dictionary (tests/fuzz/dict/). Any
# crash, sanitizer report, leak, timeout (> 10 s for one input) or out-of-memory (> 2 GB) fails
# the script; the input that caused it is left in <build>/fuzz/<target>/artifacts/ and named in
# the output. A fixed crash's input goes to
# tests/fuzz/regressions/<target>/, where test_fuzz_regressions replays it in every build.
#
# Targets: csv_table (EuRoC csv and text tables), vio_config (the VIO YAML configuration), npy,
# euroc_sensor_yaml, png_depth (16-bit / float-bytes depth PNGs). They run MDEVIO_FUZZ_PARALLEL
# (default nproc) at a time.
# Environment: MDEVIO_FUZZ_SECONDS (per target, default 30), MDEVIO_FUZZ_TARGETS (space-separated
# subset), MDEVIO_FUZZ_PARALLEL, and those of scripts/asan_build.sh. MDEVIO_FUZZ_RUNS=N runs N
# inputs per target from libFuzzer seed MDEVIO_FUZZ_SEED (default 1) instead of a time budget:
# the same inputs on every machine, so a CI run repeats exactly (CI uses it; the time cap
# MDEVIO_FUZZ_SECONDS still applies as a safety net).
# Longer local run of one target: MDEVIO_FUZZ_SECONDS=600 MDEVIO_FUZZ_TARGETS=npy \
#   bash scripts/run_fuzz.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/asan_build.sh
SECONDS_PER_TARGET=${MDEVIO_FUZZ_SECONDS:-30}
budget=()
budget_text="at most ${SECONDS_PER_TARGET} s"
if [ -n "${MDEVIO_FUZZ_RUNS:-}" ]; then
  budget=(-runs="$MDEVIO_FUZZ_RUNS" -seed="${MDEVIO_FUZZ_SEED:-1}")
  budget_text="budget $MDEVIO_FUZZ_RUNS runs from seed ${MDEVIO_FUZZ_SEED:-1}, $budget_text"
fi
TARGETS=${MDEVIO_FUZZ_TARGETS:-csv_table vio_config npy euroc_sensor_yaml png_depth}
PARALLEL=${MDEVIO_FUZZ_PARALLEL:-$(nproc)}

build_targets=()
for t in $TARGETS; do
  [ -d "tests/fuzz/corpus/$t" ] || { echo "run_fuzz.sh: no seed corpus tests/fuzz/corpus/$t" >&2; exit 1; }
  build_targets+=("fuzz_$t")
done
start=$SECONDS
asan_build "${build_targets[@]}"
echo "run_fuzz.sh: built ${build_targets[*]} in $((SECONDS - start)) s"

# fuzz_one TARGET: one bounded run; its output goes to <build>/fuzz/TARGET/fuzz.log.
fuzz_one() {
  local t=$1 work="$ASAN_BUILD_DIR/fuzz/$1"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$work/artifacts"
  local dict=()
  [ -f "tests/fuzz/dict/$t.dict" ] && dict=(-dict="tests/fuzz/dict/$t.dict")
  # The first folder receives the new inputs the fuzzer keeps; the committed one is only read.
  "$ASAN_BUILD_DIR/tests/fuzz/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" "${budget[@]}" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/artifacts/" "${dict[@]}" \
    "$work/corpus" "tests/fuzz/corpus/$t" >"$work/fuzz.log" 2>&1
}

start=$SECONDS
pids=()
names=()
failed=()
reap() {  # waits for the oldest running target
  local rc=0
  wait "${pids[0]}" || rc=$?
  [ "$rc" -eq 0 ] || failed+=("${names[0]}")
  pids=("${pids[@]:1}")
  names=("${names[@]:1}")
}
for t in $TARGETS; do
  [ "${#pids[@]}" -lt "$PARALLEL" ] || reap
  fuzz_one "$t" &
  pids+=($!)
  names+=("$t")
done
while [ "${#pids[@]}" -gt 0 ]; do reap; done

status=0
for t in $TARGETS; do
  work="$ASAN_BUILD_DIR/fuzz/$t"
  runs=$(grep -oE "^Done [0-9]+ runs" "$work/fuzz.log" | grep -oE "[0-9]+" || echo "?")
  artifacts=$(find "$work/artifacts" -type f | sort)
  if [[ " ${failed[*]} " == *" $t "* ]] || [ -n "$artifacts" ]; then
    status=1
    echo "---- fuzz_$t FAILED; last lines of $work/fuzz.log:"
    grep -vE "^#[0-9]+ +(NEW|REDUCE|pulse|RELOAD)" "$work/fuzz.log" | tail -60
    for a in $artifacts; do
      echo "run_fuzz.sh: fuzz_$t: input kept in $a; reproduce with $ASAN_BUILD_DIR/tests/fuzz/fuzz_$t $a"
    done
  else
    echo "run_fuzz.sh: fuzz_$t: $runs inputs ($budget_text), no crash ($(find "$work/corpus" -type f | wc -l) new corpus inputs)"
  fi
done
echo "run_fuzz.sh: fuzzing took $((SECONDS - start)) s"
if [ "$status" -ne 0 ]; then
  echo "run_fuzz.sh: a fuzz target crashed (see above)" >&2
  exit 1
fi
echo "run_fuzz.sh: $(echo $TARGETS | wc -w) targets, no crash"
