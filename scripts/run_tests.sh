#!/usr/bin/env bash
# Fresh machine -> dependencies, build, the whole test suite. Environment: MDEVIO_JOBS (build
# jobs, default nproc), MDEVIO_TEST_JOBS (tests at a time, default nproc).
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
ctest --output-on-failure -j"${MDEVIO_TEST_JOBS:-$(nproc)}"
echo "run_tests.sh: ctest took $((SECONDS - start)) s"
