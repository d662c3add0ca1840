#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer run of the tests of the code that reads files and
# of the depth worker (docs/reliability_ci.md). The build is scripts/asan_build.sh's (build-asan:
# clang-14, -fsanitize=address,undefined, -fno-sanitize-recover=undefined, -O1 -g with
# assertions), the one scripts/run_fuzz.sh builds its fuzz targets in, so the libraries compile
# once for both. Any sanitizer report (memory error, leak, undefined behaviour) or test failure
# fails the script.
#
# Tests run (GoogleTest executables, all their tests; those needing ../shared/data skip without
# it): the file readers and writers and what parses configuration,
#   tests/datasets/  test_text_table test_euroc_reader test_euroc_writer test_depth_map_io
#                    test_tartanair_reader test_m3ed_reader
#   tests/vio/       test_vio_config test_imu_noise_convention
#   tests/fuzz/      test_fuzz_regressions (the fuzz corpora and fixed crash inputs)
# and the depth module below the estimator, whose worker is the project's threaded code:
#   tests/depth/     test_depth_worker test_affine_alignment test_mde_depth_initialization
#                    test_ordinal_pair_selection
# Not run here, to stay in CI's time budget (about 8 minutes on 2 cores for sanitizers and
# fuzzing together): the estimator, initializer, factor, frontend, evaluation and simulator
# tests and the e2e/install tests. Building them under ASan needs the estimator, the Ceres-heavy
# factor code and the simulator (measured here: about 7 more CPU-minutes for those libraries
# alone, 2.4 for the evaluation library and its tests); the plain Release run of
# scripts/run_tests.sh still runs them all.
# Environment: MDEVIO_ASAN_TESTS (space-separated dir/test list to run instead), and those of
# scripts/asan_build.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/asan_build.sh
TESTS=${MDEVIO_ASAN_TESTS:-datasets/test_text_table datasets/test_euroc_reader
  datasets/test_euroc_writer datasets/test_depth_map_io datasets/test_tartanair_reader
  datasets/test_m3ed_reader vio/test_vio_config vio/test_imu_noise_convention
  fuzz/test_fuzz_regressions depth/test_depth_worker depth/test_affine_alignment
  depth/test_mde_depth_initialization depth/test_ordinal_pair_selection}

targets=()
for t in $TESTS; do targets+=("$(basename "$t")"); done
start=$SECONDS
asan_build "${targets[@]}"
echo "run_asan.sh: built ${#targets[@]} test programs in $((SECONDS - start)) s"

start=$SECONDS
mkdir -p "$ASAN_BUILD_DIR/asan_logs"
failed=()
passed=0
for t in $TESTS; do
  name=$(basename "$t")
  log="$ASAN_BUILD_DIR/asan_logs/$name.log"
  rc=0
  "$ASAN_BUILD_DIR/tests/$t" >"$log" 2>&1 || rc=$?
  # A report without a failing exit (a recoverable check) still fails the run.
  if [ "$rc" -ne 0 ] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$log"; then
    echo "---- $name FAILED under ASan+UBSan (exit $rc); $log:"
    tail -80 "$log"
    failed+=("$name")
  else
    passed=$((passed + 1))
    echo "run_asan.sh: $name: $(grep -E '^\[  PASSED  \]' "$log" | tail -1)"
  fi
done
echo "run_asan.sh: tests took $((SECONDS - start)) s"
echo "asan: $passed passed, ${#failed[@]} failed"
if [ "${#failed[@]}" -ne 0 ]; then
  echo "run_asan.sh: failed under ASan+UBSan: ${failed[*]}" >&2
  exit 1
fi
