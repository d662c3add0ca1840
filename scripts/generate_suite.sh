#!/usr/bin/env bash
# Generates the named simulator suite (docs/simulator.md) into one folder, one EuRoC-format
# sub-folder per sequence:
#
#   scripts/generate_suite.sh OUT_DIR [--seed N] [--threads T] [--only "name1 name2"] [extra mdevio_simulate flags]
#
# e.g.  scripts/generate_suite.sh /data/mdevio_suite
#       scripts/generate_suite.sh /tmp/suite --only "rich_handheld ground_street" --no-networks
#
# Builds mdevio_simulate (Release, in build/ unless MDEVIO_BUILD_DIR is set) when missing.
# Disk: ~4.7 MB per frame with ground-truth depth and both simulated networks (float32 .npy),
# ~37 GB for the whole suite; pass --no-depth --no-networks for images + IMU only (~2.5 GB).
# Time: ~13 min CPU for the whole suite on a 2.1 GHz core (docs/simulator.md).
# euroc_mav needs the EuRoC ground truths in ../shared/data/trajectories/euroc (or pass
# --shared-data DIR); it is skipped with a message when they are absent.
set -euo pipefail

if [[ $# -lt 1 || "$1" == -* ]]; then
  sed -n '2,17p' "$0"
  exit 2
fi
out="$1"
shift
only=""
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --only) only="$2"; shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MDEVIO_BUILD_DIR:-$repo/build}"
sim="$build/datasets/simulator/mdevio_simulate"
if [[ ! -x "$sim" ]]; then
  cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" --target mdevio_simulate -j"$(nproc)"
fi

names="${only:-$("$sim" --list | awk '{print $1}')}"
mkdir -p "$out"
shared="$repo/../shared/data"
for name in $names; do
  if [[ "$name" == euroc_mav && ! -d "$shared/trajectories/euroc" ]] &&
     ! printf '%s\n' "${extra[@]+"${extra[@]}"}" | grep -q -- '--shared-data'; then
    echo "skipping euroc_mav: $shared/trajectories/euroc not found (pass --shared-data DIR)" >&2
    continue
  fi
  echo "== $name"
  start=$(date +%s)
  "$sim" --sequence "$name" --out "$out/$name" ${extra[@]+"${extra[@]}"}
  echo "   $name took $(( $(date +%s) - start )) s (wall clock)"
done
echo "suite written to $out"
