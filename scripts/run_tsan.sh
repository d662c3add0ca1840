#!/usr/bin/env bash
# ThreadSanitizer check of the project's threads: configures a separate build (build-tsan,
# -fsanitize=thread everywhere), builds and runs test_depth_worker (the asynchronous depth worker,
# its queue and shutdown) and the estimator test that drives the real asynchronous worker
# (DepthPriorsInEstimator.AsyncWorkerDeliversLateMapsAndPriorsAppear of
# test_depth_priors_in_estimator). Any TSan report fails the script (halt_on_error=1).
# -O1 -g1 (line tables): file:line in every report at about half the build of -O2 -g; the
# estimator under TSan then builds in 4.7 CPU-minutes here (8.7 with RelWithDebInfo's -O2 -g).
#
# Old kernels aside, TSan (gcc 12) aborts with "unexpected memory mapping" when the kernel's
# mmap ASLR uses more bits than its shadow layout expects (vm.mmap_rnd_bits > 28 on x86-64).
# Then the test is re-run with ASLR off for that process (setarch -R), which needs no root.
# Environment: MDEVIO_TSAN_BUILD_DIR (default build-tsan), MDEVIO_JOBS (default nproc),
# MDEVIO_TSAN_REPEAT (repetitions of the worker's tests, default 5; the estimator test runs once),
# MDEVIO_TSAN_ESTIMATOR (default 1; 0 builds and runs the worker's test only).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/cmake_generator.sh
BUILD_DIR=${MDEVIO_TSAN_BUILD_DIR:-build-tsan}
JOBS=${MDEVIO_JOBS:-$(nproc)}
REPEAT=${MDEVIO_TSAN_REPEAT:-5}
ESTIMATOR=${MDEVIO_TSAN_ESTIMATOR:-1}

# Examples stay configured (not built): the test tree refers to example targets, so
# MDEVIO_BUILD_EXAMPLES=OFF does not configure with tests on.
cmake -S . -B "$BUILD_DIR" -DMDEVIO_SANITIZE=thread -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DMDEVIO_BUILD_BENCHMARKS=OFF >"$BUILD_DIR.configure.log" 2>&1 ||
  { cat "$BUILD_DIR.configure.log"; exit 1; }
targets=(test_depth_worker)
[ "$ESTIMATOR" = "0" ] || targets+=(test_depth_priors_in_estimator)
cmake --build "$BUILD_DIR" -j"$JOBS" --target "${targets[@]}"

export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"

# check NAME BINARY ARGS...: runs one test program under TSan; exits on a report or failure.
check() {
  local name=$1 log="$BUILD_DIR/tsan_$1.log" status=0
  shift
  "$@" >"$log" 2>&1 || status=$?
  if [ "$status" -ne 0 ] && grep -q "unexpected memory mapping" "$log"; then
    if ! command -v setarch >/dev/null; then
      cat "$log"
      echo "run_tsan.sh: TSan needs ASLR off on this kernel and setarch is missing" >&2
      exit 1
    fi
    echo "run_tsan.sh: TSan rejected the address layout; re-running $name with setarch -R (ASLR off)"
    status=0
    setarch "$(uname -m)" -R "$@" >"$log" 2>&1 || status=$?
  fi
  if [ "$status" -ne 0 ] || grep -q "WARNING: ThreadSanitizer" "$log"; then
    cat "$log"
    echo "run_tsan.sh: $name failed under ThreadSanitizer (exit $status)" >&2
    exit 1
  fi
  grep -E "^\[  PASSED  \]" "$log" | tail -1
}

check depth_worker "$BUILD_DIR/tests/depth/test_depth_worker" --gtest_repeat="$REPEAT"
echo "run_tsan.sh: no ThreadSanitizer reports in $REPEAT runs of test_depth_worker"
if [ "$ESTIMATOR" != "0" ]; then
  check estimator_async_worker "$BUILD_DIR/tests/backend/test_depth_priors_in_estimator" \
    --gtest_filter=DepthPriorsInEstimator.AsyncWorkerDeliversLateMapsAndPriorsAppear
  echo "run_tsan.sh: no ThreadSanitizer reports in the estimator's asynchronous-worker test"
fi
