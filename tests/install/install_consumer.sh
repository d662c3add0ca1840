#!/usr/bin/env bash
# Install test: cmake --install the (already built) build tree into a fresh prefix, then
# configure, build and run the out-of-tree consumer in consumer/ against it. Fails when the
# install, the package config, the consumer's build or either of its programs fails.
#   install_consumer.sh BUILD_DIR WORK_DIR CMAKE CXX_COMPILER BUILD_TYPE [LINKER_FLAGS]
set -euo pipefail
[[ $# -ge 5 ]] || { sed -n '2,5p' "$0" >&2; exit 2; }
build="$1" work="$2" cmake="$3" cxx="$4" build_type="$5" linker_flags="${6:-}"
consumer="$(cd "$(dirname "$0")" && pwd)/consumer"
rm -rf "$work" && mkdir -p "$work"
prefix="$work/prefix"

"$cmake" --install "$build" --prefix "$prefix" >"$work/install.log"
# The installed layout (README "Installing").
for f in include/mdevio/factors/depth_prior_factor.h include/mdevio/depth/affine_alignment.h \
         include/mdevio/backend/estimator_options.h include/mdevio/frontend/camera_model.h; do
  [[ -f "$prefix/$f" ]] || { echo "install_consumer: $f not installed" >&2; exit 1; }
done
if [[ -e "$prefix/include/mdevio/depth/onnx_depth_provider.h" ]]; then
  echo "install_consumer: a provider header is installed without its library" >&2
  exit 1
fi
config=$(find "$prefix" -name mdevioConfig.cmake)
[[ -n "$config" ]] || { echo "install_consumer: no mdevioConfig.cmake" >&2; exit 1; }
echo "install_consumer: installed into $prefix (${config#"$prefix"/})"

# A fresh configure: no cache from the project's build can help it find anything.
"$cmake" -S "$consumer" -B "$work/consumer-build" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE="$build_type" \
  -DCMAKE_EXE_LINKER_FLAGS="$linker_flags" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; exit 1; }
"$cmake" --build "$work/consumer-build" >"$work/build.log" 2>&1 ||
  { cat "$work/build.log"; exit 1; }
"$work/consumer-build/factors_only"
"$work/consumer-build/consumer"
