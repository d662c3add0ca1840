#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer run of the test suite's GoogleTest programs
# (docs/reliability_ci.md). The build is scripts/asan_build.sh's (build-asan: clang-14,
# -fsanitize=address,undefined, -fno-sanitize-recover=undefined, -O1 with line tables, assertions
# on), the one scripts/run_fuzz.sh builds its fuzz targets in, so the libraries compile once for
# both. Any sanitizer report (memory error, leak, undefined behaviour) or test failure fails the
# script.
#
# Default (CI): the programs that do not need the estimator or the simulator libraries, whose
# ASan build alone is about 20 CPU-minutes (docs/reliability_ci.md):
#   factors/     every test: IMU preintegration and factor, reprojection, depth prior, ordinal
#                hinge, SO(3), marginalization, a factor-graph solve
#   frontend/    every test but test_tracker_on_simulator (camera models, KLT, DIFT, detector,
#                fundamental-matrix rejection, depth sampling, real EuRoC/TartanAir frames)
#   datasets/    every reader and writer;  evaluation/  alignment, association, ATE, RPE, I/O
#   depth/       worker, alignment, MDI, ordinal pairs (not the providers, which need OpenCV dnn)
#   vio/         configuration and IMU-noise convention;  fuzz/  the fuzz corpora and crash inputs
# MDEVIO_ASAN_ALL=1: every GoogleTest program of the tree (also the initializer, estimator, depth
# priors in the estimator, simulator, VIO input/stream, reliability catalogue; measured clean on
# 2026-12-18), each without its longest tests (MDEVIO_ASAN_EXCLUDE: over 5 s in the Release build,
# 30-90 s under ASan; shorter tests of the same program run the same code). Not run here in
# either mode: the script-driven ctests (e2e runs of mdevio_vio, fault injection, endurance,
# install, ROS node), which the Release run of scripts/run_tests.sh runs.
# Environment: MDEVIO_ASAN_TESTS (space-separated program names to run instead), MDEVIO_ASAN_ALL,
# MDEVIO_ASAN_EXCLUDE (GoogleTest patterns, ':'-separated; "" for none), MDEVIO_ASAN_PARALLEL
# (programs at a time, default nproc), and those of scripts/asan_build.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/asan_build.sh
EXCLUDE=${MDEVIO_ASAN_EXCLUDE-TrackerOnSimulator.RichVsLowTextureAccuracyTrackLengthsAndDift:DepthPriorsInEstimator.CorrelatedErrorPriorsOnlyComplementGeometry:DepthPriorsInEstimator.GateDropsFlickeringPriors:DepthPriorsInEstimator.ExactMapsAlignAndAddPriors:DepthPriorsInEstimator.DepthResidualsReduceInverseDepthError:DepthPriorsInEstimator.OrdinalHingesInactiveAtTheTruth:SlidingWindowEstimator.EstimatesTheCameraImuTimeOffset:SlidingWindowEstimator.RefinesThePerturbedExtrinsic:VioStream.TheInterleavingOfTheStreamsDoesNotChangeTheResult}
PARALLEL=${MDEVIO_ASAN_PARALLEL:-$(nproc)}

start=$SECONDS
asan_configure
if [ -n "${MDEVIO_ASAN_TESTS:-}" ]; then
  read -r -a targets <<<"$MDEVIO_ASAN_TESTS"
elif [ "${MDEVIO_ASAN_ALL:-0}" = "0" ]; then
  targets=(test_so3 test_imu_preintegration test_imu_factor test_reprojection_factor
    test_depth_prior_factor test_ordinal_hinge_factor test_marginalization test_factor_graph_solve
    test_camera_models test_depth_sampling test_dift test_dift_on_tartanair
    test_fundamental_rejection test_klt_tracker test_occlusion_edges test_shi_tomasi_detector
    test_tracker_on_euroc test_text_table test_euroc_reader test_euroc_writer test_depth_map_io test_tartanair_reader
    test_m3ed_reader test_alignment test_association test_ate test_rpe test_trajectory_io
    test_evo_oracle test_depth_worker test_affine_alignment test_mde_depth_initialization
    test_ordinal_pair_selection test_vio_config test_imu_noise_convention test_fuzz_regressions)
else
  # Every test program the configured tree defines (test_rosbag_reader only with ROS found).
  mapfile -t targets < <(cmake --build "$ASAN_BUILD_DIR" --target help |
                         sed -n 's/^\.\.\. \(test_[a-z0-9_]*\)$/\1/p' | sort -u)
fi
[ "${#targets[@]}" -gt 0 ] || { echo "run_asan.sh: no test programs" >&2; exit 1; }
asan_build "${targets[@]}"
echo "run_asan.sh: built ${#targets[@]} test programs in $((SECONDS - start)) s"

start=$SECONDS
logs="$ASAN_BUILD_DIR/asan_logs"
rm -rf "$logs" && mkdir -p "$logs"
# run_one NAME: runs one program; its log and exit status go to $logs.
run_one() {
  local name=$1 bin rc=0
  bin=$(find "$ASAN_BUILD_DIR/tests" -type f -name "$name" -perm -u+x | head -1)
  if [ -z "$bin" ]; then echo "missing" >"$logs/$name.rc"; return; fi
  "$bin" --gtest_filter="-$EXCLUDE" >"$logs/$name.log" 2>&1 || rc=$?
  echo "$rc" >"$logs/$name.rc"
}
export -f run_one
export ASAN_BUILD_DIR EXCLUDE logs
printf '%s\n' "${targets[@]}" | xargs -P "$PARALLEL" -I{} bash -c 'run_one {}'

failed=()
passed=0
for name in "${targets[@]}"; do
  log="$logs/$name.log" rc=$(cat "$logs/$name.rc" 2>/dev/null || echo "no status")
  # A report without a failing exit (a recoverable check) still fails the run.
  if [ "$rc" != 0 ] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$log"; then
    echo "---- $name FAILED under ASan+UBSan (exit $rc); $log:"
    tail -80 "$log" 2>/dev/null || true
    failed+=("$name")
  else
    passed=$((passed + 1))
    echo "run_asan.sh: $name: $(grep -E '^\[  PASSED  \]' "$log" | tail -1)"
  fi
done
echo "run_asan.sh: tests took $((SECONDS - start)) s"
echo "asan: $passed programs passed, ${#failed[@]} failed"
if [ "${#failed[@]}" -ne 0 ]; then
  echo "run_asan.sh: failed under ASan+UBSan: ${failed[*]}" >&2
  exit 1
fi
