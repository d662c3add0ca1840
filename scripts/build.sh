#!/usr/bin/env bash
# Configures and builds MDE-VIO in ./build (Release; Ninja when installed, see
# cmake_generator.sh). Extra arguments go to cmake configure.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/cmake_generator.sh
BUILD_DIR=${MDEVIO_BUILD_DIR:-build}
JOBS=${MDEVIO_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" >"$BUILD_DIR.configure.log" 2>&1 ||
  { cat "$BUILD_DIR.configure.log"; exit 1; }
cmake --build "$BUILD_DIR" -j"$JOBS"
