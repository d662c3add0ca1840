#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer run of the test suite's GoogleTest programs
# (docs/reliability_ci.md). The build is scripts/asan_build.sh's (build-asan: clang-14,
# -fsanitize=address,undefined, -fno-sanitize-recover=undefined, -O1 with line tables, assertions
# on), the one scripts/run_fuzz.sh builds its fuzz targets in, so the libraries compile once for
# both. Any sanitizer report (memory error, leak, undefined behaviour) or test failure fails the
# script.
#
# Default (CI): every GoogleTest program of the tree (factors, frontend, readers and writers,
# evaluation, depth module and providers, initializer, estimator, depth priors in the
# estimator, simulator, VIO configuration, input and stream, the reliability catalogue, the
# fuzz regressions), each without its longest tests (MDEVIO_ASAN_EXCLUDE: over about 20 s under
# ASan; a shorter test of the same program runs the same code, named beside each below).
# Not run here: the script-driven ctests (e2e runs of mdevio_vio, fault injection, endurance,
# install, ROS node), which the Release run of scripts/run_tests.sh runs.
# MDEVIO_ASAN_QUICK=1: only the programs that need neither the estimator nor the simulator
# libraries (about a third of the build; the set CI ran before 2026-12-22).
# Environment: MDEVIO_ASAN_TESTS (space-separated program names to run instead),
# MDEVIO_ASAN_QUICK, MDEVIO_ASAN_EXCLUDE (GoogleTest patterns, ':'-separated; "" for none),
# MDEVIO_ASAN_PARALLEL (programs at a time, default nproc), and those of scripts/asan_build.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/asan_build.sh
# The longest tests under ASan (over about 20 s here; the Release run of every one is in ctest),
# each beside a shorter test of the same program that runs the same code: the tracker's
# rich-vs-lowtex comparison (the tracker's unit tests); eight depth-prior tests that run the
# window of the five kept ones (together MDI, r_D, r_O, the asynchronous worker,
# marginalization with depth residuals, invalid maps) with other maps or options;
# the estimator's time-offset and extrinsic estimation (the solver paths of
# TracksGroundTruthWithNoisyPixels with two more blocks); the second re-initialization test
# (ReinitializationFromTheBridgeKeepsTheScale stays); the bit-for-bit reruns (the same code
# twice); VioStream's interleavings (the stream's other tests).
EXCLUDE=${MDEVIO_ASAN_EXCLUDE-TrackerOnSimulator.RichVsLowTextureAccuracyTrackLengthsAndDift:DepthPriorsInEstimator.CorrelatedErrorPriorsOnlyComplementGeometry:DepthPriorsInEstimator.GateDropsFlickeringPriors:DepthPriorsInEstimator.ExactMapsAlignAndAddPriors:DepthPriorsInEstimator.DepthResidualsReduceInverseDepthError:DepthPriorsInEstimator.OrdinalHingesInactiveAtTheTruth:DepthPriorsInEstimator.MdiGateRefusesFlickeringMapsAndKeepsExactOnes:DepthPriorsInEstimator.MdiDoesNotStarveTheAlignment:DepthPriorsInEstimator.TwoRunsWithDepthAgreeBitForBit:SlidingWindowEstimator.EstimatesTheCameraImuTimeOffset:SlidingWindowEstimator.RefinesThePerturbedExtrinsic:SlidingWindowEstimator.ReinitializationKeepsTheWorldFrame:SlidingWindowEstimator.TwoRunsAgreeBitForBit:VioStream.TheInterleavingOfTheStreamsDoesNotChangeTheResult}
PARALLEL=${MDEVIO_ASAN_PARALLEL:-$(nproc)}

start=$SECONDS
asan_configure
if [ -n "${MDEVIO_ASAN_TESTS:-}" ]; then
  read -r -a targets <<<"$MDEVIO_ASAN_TESTS"
elif [ "${MDEVIO_ASAN_QUICK:-0}" != "0" ]; then
  targets=(test_so3 test_imu_preintegration test_imu_factor test_reprojection_factor
    test_depth_prior_factor test_ordinal_hinge_factor test_marginalization test_factor_graph_solve
    test_camera_models test_depth_sampling test_dift test_dift_on_tartanair
    test_fundamental_rejection test_klt_tracker test_occlusion_edges test_shi_tomasi_detector
    test_tracker_on_euroc test_text_table test_euroc_reader test_euroc_writer test_depth_map_io
    test_tartanair_reader test_m3ed_reader test_alignment test_association test_ate test_rpe
    test_trajectory_io test_evo_oracle test_depth_worker test_affine_alignment
    test_mde_depth_initialization test_ordinal_pair_selection test_vio_config
    test_imu_noise_convention test_fuzz_regressions)
else
  # Every test program the configured tree defines (test_rosbag_reader only with ROS found).
  # (Make lists targets as "... test_x", Ninja as "test_x: phony".)
  mapfile -t targets < <(cmake --build "$ASAN_BUILD_DIR" --target help |
                         sed -n 's/^\(\.\.\. \)\{0,1\}\(test_[a-z0-9_]*\)\(: phony\)\{0,1\}$/\2/p' |
                         sort -u)
fi
# The estimator's two programs first: they take most of the run, and last they would run alone.
mapfile -t targets < <(printf '%s\n' "${targets[@]}" |
                       awk '/^test_(depth_priors_in|sliding_window)_estimator$/ {print; next}
                            {rest[n++] = $0} END {for (i = 0; i < n; i++) print rest[i]}')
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
