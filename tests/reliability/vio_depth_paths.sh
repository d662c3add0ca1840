#!/usr/bin/env bash
# Where relative depth paths are looked up (docs/configuration.md, depth_folder): a map folder
# next to the configuration file is found from another working directory, and a folder that is
# nowhere gives an error naming the key and every place tried, before any frame is processed;
# depth keys given to a variant without depth are named on a warning line.
#   vio_depth_paths.sh MDEVIO_SIMULATE MDEVIO_VIO WORK_DIR
set -euo pipefail
[[ $# -eq 3 ]] || { sed -n '2,5p' "$0" >&2; exit 2; }
sim="$1" vio="$2" work="$3"
rm -rf "$work" && mkdir -p "$work/cfg" "$work/elsewhere"
"$sim" --sequence rich_handheld --seed 1 --duration 6 --out "$work/seq" --no-depth --threads 1 \
  >"$work/sim.log"
# The stable network's maps move out of the sequence, next to the configuration.
mv "$work/seq/mav0/depth_stable" "$work/cfg/maps"
rm -rf "$work/seq/mav0/depth_flicker"
printf 'variant: dr_mdi\ndepth_source: files\ndepth_folder: maps\n' >"$work/cfg/found.yaml"
printf 'variant: dr_mdi\ndepth_source: files\ndepth_folder: nowhere\n' >"$work/cfg/missing.yaml"

cd "$work/elsewhere"
"$vio" --euroc ../seq --config ../cfg/found.yaml --out traj.txt >found.log 2>&1 ||
  { cat found.log; echo "vio_depth_paths: the run with maps next to the config failed" >&2; exit 1; }
cat found.log
# The summary's depth line: a share of frames with a usable map above zero.
grep -Eq "frames with a usable map [1-9]" found.log ||
  { echo "vio_depth_paths: no frame had a usable map" >&2; exit 1; }

status=0
"$vio" --euroc ../seq --config ../cfg/missing.yaml --out traj2.txt >missing.log 2>&1 || status=$?
cat missing.log
[[ $status -ne 0 ]] || { echo "vio_depth_paths: a missing depth_folder was accepted" >&2; exit 1; }
grep -Eq "missing.yaml: depth_folder 'nowhere' is not a folder \(looked in [^,]*seq/nowhere, [^,]*cfg/nowhere, and the working directory\)" missing.log ||
  { echo "vio_depth_paths: the error does not name the key and the places tried" >&2; exit 1; }
"$vio" --euroc ../seq --config ../cfg/found.yaml --variant baseline --out traj3.txt >baseline.log 2>&1 ||
  { cat baseline.log; echo "vio_depth_paths: the baseline run failed" >&2; exit 1; }
grep -q "found.yaml: variant baseline uses no depth maps, so these keys have no effect: depth_source, depth_folder" baseline.log ||
  { cat baseline.log; echo "vio_depth_paths: no warning about the unused depth keys" >&2; exit 1; }
echo "vio_depth_paths: maps found next to the configuration; the missing folder named"
