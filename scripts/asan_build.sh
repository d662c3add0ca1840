# Sourced by run_asan.sh and run_fuzz.sh: the one clang build both use (build-asan), so that the
# sanitizer test run and the fuzz targets compile the libraries once.
#   clang-14, AddressSanitizer + UndefinedBehaviorSanitizer (without object-size, see below),
#   -fno-sanitize-recover=undefined (UB aborts), -O1 with line tables (-gline-tables-only),
#   assertions on (no NDEBUG), libFuzzer coverage instrumentation (MDEVIO_BUILD_FUZZERS=ON),
#   benchmarks off.
# Environment: MDEVIO_ASAN_BUILD_DIR (default build-asan), MDEVIO_JOBS (default nproc),
# MDEVIO_CLANG_VERSION (default 14).
source "$(dirname "${BASH_SOURCE[0]}")/cmake_generator.sh"
ASAN_BUILD_DIR=${MDEVIO_ASAN_BUILD_DIR:-build-asan}
ASAN_JOBS=${MDEVIO_JOBS:-$(nproc)}
CLANG_VERSION=${MDEVIO_CLANG_VERSION:-14}

# asan_configure: configures the build the first time (or after a change of these flags).
# -gline-tables-only: file:line in every report's stack at a fraction of full debug info's
# compile time (the template-heavy factor and estimator code).
asan_configure() {
  local cc="clang-$CLANG_VERSION" cxx="clang++-$CLANG_VERSION"
  local flags="-O1 -gline-tables-only"
  # UBSan's object-size check is left out: ASan's redzones catch the same out-of-bounds accesses
  # at run time, and the check costs a fifth to a quarter of the compile time of the Eigen-heavy
  # files (visual_inertial_alignment.cpp 31.6 -> 23.2 CPU-s, test_imu_factor.cpp 33.8 -> 28.0).
  local no_sanitize="object-size"
  if ! command -v "$cxx" >/dev/null; then
    echo "asan_build: $cxx not found (scripts/install_deps.sh installs clang-$CLANG_VERSION)" >&2
    return 1
  fi
  if [ ! -f "$ASAN_BUILD_DIR/CMakeCache.txt" ] ||
     ! grep -q "^CMAKE_CXX_FLAGS_RELWITHDEBINFO:STRING=$flags\$" "$ASAN_BUILD_DIR/CMakeCache.txt" ||
     ! grep -q "^MDEVIO_NO_SANITIZE:STRING=$no_sanitize\$" "$ASAN_BUILD_DIR/CMakeCache.txt"; then
    CC=$cc CXX=$cxx cmake -S . -B "$ASAN_BUILD_DIR" \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" \
      -DMDEVIO_SANITIZE=address,undefined -DMDEVIO_NO_SANITIZE="$no_sanitize" \
      -DCMAKE_CXX_FLAGS="-fno-sanitize-recover=undefined" \
      -DMDEVIO_BUILD_FUZZERS=ON -DMDEVIO_BUILD_BENCHMARKS=OFF \
      >"$ASAN_BUILD_DIR.configure.log" 2>&1 || { cat "$ASAN_BUILD_DIR.configure.log"; return 1; }
  fi
}

# asan_build TARGET...: configures (first time) and builds the given targets.
asan_build() {
  asan_configure
  cmake --build "$ASAN_BUILD_DIR" -j"$ASAN_JOBS" --target "$@"
}

# Sanitizer reports stop the process with a non-zero exit; stacks are symbolized when
# llvm-symbolizer is installed.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
if [ -z "${ASAN_SYMBOLIZER_PATH:-}" ] && [ -x "/usr/lib/llvm-$CLANG_VERSION/bin/llvm-symbolizer" ]; then
  export ASAN_SYMBOLIZER_PATH="/usr/lib/llvm-$CLANG_VERSION/bin/llvm-symbolizer"
fi
