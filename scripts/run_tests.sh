#!/usr/bin/env bash
# Fresh machine -> dependencies, build, the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
cd "${MDEVIO_BUILD_DIR:-build}"
ctest --output-on-failure -j"${MDEVIO_JOBS:-$(nproc)}"
