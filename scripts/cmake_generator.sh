# Sourced by the build scripts (build.sh, asan_build.sh, run_tsan.sh): configure new build
# folders for Ninja when it is installed, unless CMAKE_GENERATOR is set. Why: Ninja compiles a
# program's own files while the libraries it links are still being built, where Make waits for
# each library target, leaving a core idle behind the long estimator files (the ASan build of the
# 57 test programs here: 502 s with Ninja, 794 s with Make, -j2). A folder already configured
# keeps its generator (CMake ignores CMAKE_GENERATOR then).
if [ -z "${CMAKE_GENERATOR:-}" ] && command -v ninja >/dev/null; then
  export CMAKE_GENERATOR=Ninja
fi
