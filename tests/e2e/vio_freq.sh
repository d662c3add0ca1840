#!/usr/bin/env bash
# VINS-Mono's freq through the whole program: with `freq: 10` appended to the configuration, a
# 20 Hz simulated camera is tracked on every image and every second frame reaches the estimator
# (the first image only starts the rate clock); without freq every frame does. The timing file
# has one line per estimator frame. With a depth variant, the worker gets only those frames (a
# network run for a frame the estimator never sees is wasted).
#   vio_freq.sh MDEVIO_VIO CONFIG WORK_DIR PRESET SEED DURATION_S
set -euo pipefail
[[ $# -eq 6 ]] || { sed -n '2,6p' "$0" >&2; exit 2; }
vio="$1" config="$2" work="$3" preset="$4" seed="$5" duration="$6"
rm -rf "$work" && mkdir -p "$work"
{ cat "$config"; echo; echo "freq: 10"; } >"$work/config_freq.yaml"
"$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$work/config_freq.yaml" \
  --quiet --out "$work/traj.txt" --timing "$work/timing.txt" --variant dr_mdi \
  --depth-source sim_stable >"$work/vio.log"
line=$(grep -E '^  freq 10: [0-9]+ frames tracked, [0-9]+ of them to the estimator' "$work/vio.log") ||
  { cat "$work/vio.log"; echo "no freq line in the summary"; exit 1; }
tracked=$(echo "$line" | awk '{ print $3 }')
backend=$(echo "$line" | awk '{ print $6 }')
rows=$(grep -vc '^#' "$work/timing.txt")
[[ $rows -eq $backend ]] || { echo "timing has $rows frames, summary says $backend"; exit 1; }
submitted=$(grep -oE 'depth worker \([^)]*\): [0-9]+ submitted' "$work/vio.log" | grep -oE '[0-9]+ submitted' |
  awk '{ print $1 }')
[[ "$submitted" -eq $backend ]] ||
  { echo "depth worker got $submitted frames, the estimator $backend"; exit 1; }
share=$(grep -oE 'frames with a usable map [0-9]+%' "$work/vio.log" | grep -oE '[0-9]+')
[[ "$share" -ge 90 ]] || { echo "usable maps on $share % of the estimator's frames"; exit 1; }
# Frames 2, 4, 6, ... of the tracked ones.
expected=$(( (tracked - 1) / 2 ))
[[ $backend -eq $expected ]] ||
  { echo "freq 10 on 20 Hz: $backend of $tracked frames to the estimator, expected $expected"; exit 1; }
"$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$config" --quiet \
  --out "$work/traj_all.txt" --timing "$work/timing_all.txt" >"$work/vio_all.log"
all=$(grep -vc '^#' "$work/timing_all.txt")
[[ $all -eq $tracked ]] || { echo "without freq: $all estimator frames, expected $tracked"; exit 1; }
! grep -q 'frames tracked' "$work/vio_all.log" || { echo "freq line without freq"; exit 1; }
echo "freq 10: $backend of $tracked frames to the estimator and the depth worker; without freq: $all"
