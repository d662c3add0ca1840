#!/usr/bin/env bash
# Fresh machine -> dependencies, build, the main job.
# Today the main job is the drop-in factor demo: a small visual-inertial problem with IMU,
# reprojection, depth-prior and ordinal factors solved from a perturbed start, followed by
# the factor microbenchmark summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
BUILD_DIR=${MDEVIO_BUILD_DIR:-build}
"$BUILD_DIR/examples/factor_graph_demo"
for b in bench_imu bench_visual_factors; do
  if [ -x "$BUILD_DIR/benchmarks/$b" ]; then
    "$BUILD_DIR/benchmarks/$b" --benchmark_min_time=0.05
  fi
done
