#!/usr/bin/env bash
# Integration variants x simulator sequences x seeds -> ATE table like the paper's Tables 2-3.
#
#   scripts/run_variants.sh OUT_DIR [--seeds "1"] [--only "seq ..."] [--cases "case ..."]
#                           [--jobs 2] [--duration S]
#
# A case is VARIANT:NETWORK[:nogate], e.g. dr_mdi:sim_stable or dr_mdi:sim_flicker:nogate
# (variance gate off); baseline needs no network ("baseline"). Default cases: baseline and all
# six depth variants with the stable network, and dr_mdi, dr_orc_mdi with the flicker network
# with the gate on and off. Each run is one mdevio_vio process (config/sim_default.yaml), its
# outputs in OUT_DIR/<sequence>_s<seed>/<case>/ (traj, gt, timing, vio.log, eval.json); runs
# whose eval.json exists are skipped, so an interrupted batch resumes. --duration shortens every
# sequence (0: the presets). At the end OUT_DIR/variants.md holds per sequence the median ATE
# (Sim(3)) over seeds, X where a run diverged (no pose, or ATE > 10 % of the path), the change
# against the baseline in %, the median final Sim(3) scale, and backend ms per frame.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:?usage: scripts/run_variants.sh OUT_DIR [options]}"
shift
seeds="1"
only="rich_handheld lowtex_corridor ground_street fast_stairwell long_ground_10hz blank_walls gentle_start dim_fast_blur euroc_mav"
cases="baseline mdi:sim_stable dr_mdi:sim_stable orc_mdi:sim_stable dr_orc_mdi:sim_stable inverse_dift:sim_stable metric_dift:sim_stable dr_mdi:sim_flicker dr_mdi:sim_flicker:nogate dr_orc_mdi:sim_flicker dr_orc_mdi:sim_flicker:nogate"
jobs=2
duration=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --cases) cases="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    *) echo "run_variants.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
BUILD_DIR=${MDEVIO_BUILD_DIR:-build}
if [[ ! -x "$BUILD_DIR/examples/vio/mdevio_vio" || ! -x "$BUILD_DIR/evaluation/mdevio_eval" ]]; then
  MDEVIO_BUILD_DIR="$BUILD_DIR" bash scripts/build.sh
fi
mkdir -p "$out"
export BUILD_DIR out duration
export SHARED="${MDEVIO_SHARED_DATA:-$PWD/../shared/data}" CONFIG="$PWD/config/sim_default.yaml"

run_one() {
  local seq="$1" seed="$2" case="$3"
  local dir="$out/${seq}_s${seed}/${case//:/_}"
  [[ -f "$dir/eval.json" || -f "$dir/failed" ]] && return 0
  mkdir -p "$dir"
  IFS=: read -r variant network gate <<<"$case"
  cp "$CONFIG" "$dir/config.yaml"
  [[ "$gate" == nogate ]] && echo "variance_gate: 0" >>"$dir/config.yaml"
  local rc=0
  "$BUILD_DIR/examples/vio/mdevio_vio" --sim "$seq" --seed "$seed" --duration "$duration" \
    --shared-data "$SHARED" --config "$dir/config.yaml" --variant "$variant" \
    --depth-source "${network:-none}" --out "$dir/traj.txt" --gt-out "$dir/gt.txt" \
    --timing "$dir/timing.txt" --quiet >"$dir/vio.log" 2>&1 || rc=$?
  if [[ $rc -eq 0 ]] && "$BUILD_DIR/evaluation/mdevio_eval" --gt "$dir/gt.txt" \
      --est "$dir/traj.txt" --align sim3 --json "$dir/eval.json" >"$dir/eval.log" 2>&1; then
    echo "done: $seq seed $seed $case"
  else
    echo "$rc" >"$dir/failed"
    echo "FAILED: $seq seed $seed $case (exit $rc, see $dir/vio.log)"
  fi
}
export -f run_one
total=0
for seed in $seeds; do for seq in $only; do for c in $cases; do
  echo "$seq $seed $c"; total=$((total + 1)); done; done; done >"$out/jobs.txt"
echo "run_variants.sh: $total runs, $jobs at a time, into $out"
n=0
xargs -P "$jobs" -n 3 bash -c 'run_one "$0" "$1" "$2"' <"$out/jobs.txt" |
  while read -r line; do n=$((n + 1)); echo "[$n/$total] $line"; done
/usr/bin/python3 scripts/variants_table.py "$out" --seeds "$seeds" --only "$only" --cases "$cases" \
  >"$out/variants.md"
cat "$out/variants.md"
