#!/usr/bin/env bash
# ThreadSanitizer check of the asynchronous depth worker (the project's one place with threads
# and queues): configures a separate build (build-tsan, -fsanitize=thread everywhere), builds only
# test_depth_worker and runs it; any TSan report fails the script (halt_on_error=1).
#
# Old kernels aside, TSan (gcc 12) aborts with "unexpected memory mapping" when the kernel's
# mmap ASLR uses more bits than its shadow layout expects (vm.mmap_rnd_bits > 28 on x86-64).
# Then the test is re-run with ASLR off for that process (setarch -R), which needs no root.
# Environment: MDEVIO_TSAN_BUILD_DIR (default build-tsan), MDEVIO_JOBS (default nproc),
# MDEVIO_TSAN_REPEAT (test repetitions, default 5).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${MDEVIO_TSAN_BUILD_DIR:-build-tsan}
JOBS=${MDEVIO_JOBS:-$(nproc)}
REPEAT=${MDEVIO_TSAN_REPEAT:-5}

# Examples stay configured (not built): the test tree refers to example targets, so
# MDEVIO_BUILD_EXAMPLES=OFF does not configure with tests on.
cmake -S . -B "$BUILD_DIR" -DMDEVIO_SANITIZE=thread -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMDEVIO_BUILD_BENCHMARKS=OFF >"$BUILD_DIR.configure.log" 2>&1 ||
  { cat "$BUILD_DIR.configure.log"; exit 1; }
cmake --build "$BUILD_DIR" -j"$JOBS" --target test_depth_worker

TEST_BIN="$BUILD_DIR/tests/depth/test_depth_worker"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
LOG="$BUILD_DIR/tsan_depth_worker.log"

run() { "$@" --gtest_repeat="$REPEAT" >"$LOG" 2>&1; }

status=0
run "$TEST_BIN" || status=$?
if [ "$status" -ne 0 ] && grep -q "unexpected memory mapping" "$LOG"; then
  if ! command -v setarch >/dev/null; then
    cat "$LOG"
    echo "run_tsan.sh: TSan needs ASLR off on this kernel and setarch is missing" >&2
    exit 1
  fi
  echo "run_tsan.sh: TSan rejected the address layout; re-running with setarch -R (ASLR off)"
  status=0
  run setarch "$(uname -m)" -R "$TEST_BIN" || status=$?
fi
if [ "$status" -ne 0 ] || grep -q "WARNING: ThreadSanitizer" "$LOG"; then
  cat "$LOG"
  echo "run_tsan.sh: test_depth_worker failed under ThreadSanitizer (exit $status)" >&2
  exit 1
fi
grep -E "^\[  PASSED  \]" "$LOG" | tail -1
echo "run_tsan.sh: no ThreadSanitizer reports in $REPEAT runs of test_depth_worker"
