#!/usr/bin/env bash
# Installs MDE-VIO's build and test dependencies from Debian packages, only when missing.
# Idempotent: a second run installs nothing. Needs root (or sudo) the first time.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libceres-dev libsuitesparse-dev libopencv-dev libnlopt-cxx-dev
  libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev libcli11-dev libhdf5-dev
  python3 python3-numpy python3-matplotlib python3-nlopt
  # scripts/run_asan.sh and run_fuzz.sh: clang with its sanitizer and libFuzzer runtimes
  clang-14 libclang-rt-14-dev llvm-14
)
# ROS 1 (optional; cmake/MdevioRos.cmake): the bag reader (mdevio_vio --bag), the node
# (mdevio_node) and a master for its test. MDEVIO_WITH_ROS=OFF skips them.
if [ "${MDEVIO_WITH_ROS:-AUTO}" != "OFF" ]; then
  PACKAGES+=(
    librosbag-storage-dev libsensor-msgs-dev libclass-loader-dev librcpputils-dev
    librcutils-dev libament-index-cpp-dev
    libroscpp-dev libnav-msgs-dev libtf2-msgs-dev python3-rosmaster
  )
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[install_deps] all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO="sudo"; else
    echo "[install_deps] missing packages: ${missing[*]}; run as root or install sudo" >&2
    exit 1
  fi
fi
echo "[install_deps] installing: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
