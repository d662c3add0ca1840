#!/usr/bin/env bash
# Offline runs repeat bit for bit: mdevio_vio twice on the same simulated sequence while two
# busy loops keep both cores loaded; the trajectories must be identical byte for byte, and so
# must every column of the timing file that is not a wall-clock time.
#   vio_repeatable.sh MDEVIO_VIO CONFIG WORK_DIR PRESET SEED DURATION_S
set -euo pipefail
[[ $# -eq 6 ]] || { sed -n '2,5p' "$0" >&2; exit 2; }
vio="$1" config="$2" work="$3" preset="$4" seed="$5" duration="$6"
rm -rf "$work" && mkdir -p "$work"
hogs=()
trap 'kill "${hogs[@]}" 2>/dev/null || true' EXIT
for _ in 1 2; do
  ( while :; do :; done ) &
  hogs+=($!)
done
for run in a b; do
  "$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$config" --quiet \
    --out "$work/traj_$run.txt" --timing "$work/timing_$run.txt" >"$work/vio_$run.log"
  # t_ns, features, iterations, status, td, behind_camera, solve_ok: no wall-clock columns.
  awk '!/^#/ { print $1, $6, $7, $8, $9, $10, $11 }' "$work/timing_$run.txt" >"$work/steps_$run.txt"
done
lines=$(wc -l <"$work/traj_a.txt")
[[ $lines -gt 0 ]] || { echo "no poses written"; exit 1; }
cmp "$work/traj_a.txt" "$work/traj_b.txt"
cmp "$work/steps_a.txt" "$work/steps_b.txt"
echo "repeatable: $lines poses identical byte for byte under load ($(sha1sum <"$work/traj_a.txt" | cut -c1-12))"
