#!/usr/bin/env bash
# Fresh machine -> dependencies, build, the whole test suite. Environment: MDEVIO_JOBS (build
# jobs, default nproc), MDEVIO_TEST_JOBS (tests at a time, default nproc + 1: the script-driven
# tests wait on files and processes for about a fifth of their time, so nproc tests leave cores
# idle; ctest on this 2-core machine: 273 s with 3 at a time, 305 s with 2, same build, idle).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
bash scripts/install_deps.sh
echo "run_tests.sh: dependencies took $((SECONDS - start)) s"
start=$SECONDS
bash scripts/build.sh
echo "run_tests.sh: build took $((SECONDS - start)) s"
start=$SECONDS
cd "${MDEVIO_BUILD_DIR:-build}"
ctest --output-on-failure -j"${MDEVIO_TEST_JOBS:-$(($(nproc) + 1))}"
echo "run_tests.sh: ctest took $((SECONDS - start)) s"
