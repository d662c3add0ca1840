#!/usr/bin/env bash
# Runs the baseline VIO (mdevio_vio) on simulator suite sequences, rendered on the fly, and
# evaluates each run (ATE after Sim(3) alignment):
#
#   scripts/run_suite.sh OUT_DIR [--seeds "1 2 3 4 5"] [--only "rich_handheld ground_street"]
#                        [--config config/sim_default.yaml] [--jobs 2]
#
# Writes OUT_DIR/<sequence>_s<seed>/{traj,gt,timing}.txt, vio.log, eval.json, and the table
# OUT_DIR/results.md (one row per run, then per-sequence medians). A run is marked X when it
# fails, never initializes, or ends with an ATE above 10 % of the path (diverged).
# Uses the binaries in build/ (or MDEVIO_BUILD_DIR), built by scripts/build.sh when missing.
# --jobs N runs N sequences at once: timing columns are then contended (use --jobs 1 for speed).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || "$1" == -* ]]; then
  sed -n '2,13p' "$0"
  exit 2
fi
out="$1"
shift
seeds="1 2 3 4 5"
only="rich_handheld lowtex_corridor ground_street fast_stairwell long_ground_10hz blank_walls gentle_start dim_fast_blur euroc_mav"
config=config/sim_default.yaml
jobs=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    *) echo "run_suite.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
BUILD_DIR=${MDEVIO_BUILD_DIR:-build}
if [[ ! -x "$BUILD_DIR/examples/vio/mdevio_vio" || ! -x "$BUILD_DIR/evaluation/mdevio_eval" ]]; then
  MDEVIO_BUILD_DIR="$BUILD_DIR" bash scripts/build.sh
fi
mkdir -p "$out"
export BUILD_DIR config out

run_one() {
  local seq="$1" seed="$2" dir="$out/${1}_s${2}"
  mkdir -p "$dir"
  local rc=0
  "$BUILD_DIR/examples/vio/mdevio_vio" --sim "$seq" --seed "$seed" --config "$config" \
    --out "$dir/traj.txt" --gt-out "$dir/gt.txt" --timing "$dir/timing.txt" --quiet \
    >"$dir/vio.log" 2>&1 || rc=$?
  echo "$rc" >"$dir/rc"
  if [[ $rc -eq 0 ]]; then
    "$BUILD_DIR/evaluation/mdevio_eval" --gt "$dir/gt.txt" --est "$dir/traj.txt" --align sim3 \
      --json "$dir/eval.json" >"$dir/eval.log" 2>&1 || echo "eval failed" >>"$dir/eval.log"
  fi
  echo "done: $seq seed $seed (exit $rc)"
}
export -f run_one
for seq in $only; do for seed in $seeds; do echo "$seq $seed"; done; done |
  xargs -P "$jobs" -n 2 bash -c 'run_one "$0" "$1"'

# Table: one row per run, then the median over seeds per sequence.
{
  echo "| sequence | seed | path (m) | init (s) | re-inits (bridged) | ATE RMSE (m) | % of path | backend median / 95% (ms) | frontend median (ms) | CPU / duration |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  for seq in $only; do
    for seed in $seeds; do
      dir="$out/${seq}_s${seed}"
      path=$(awk '!/^#/ { if (n++) d += sqrt(($2-x)^2 + ($3-y)^2 + ($4-z)^2); x=$2; y=$3; z=$4 }
                  END { printf "%.1f", d }' "$dir/gt.txt" 2>/dev/null || echo 0)
      init=$(sed -n 's/.*initialized at \([0-9.]*\) s.*/\1/p' "$dir/vio.log")
      re=$(sed -n 's/.*re-initializations: \([0-9]*\) (\([0-9]*\) in.*/\1 (\2)/p' "$dir/vio.log")
      be=$(sed -n 's/.*backend ms per frame: median \([0-9.]*\), 95% \([0-9.]*\).*/\1 \/ \2/p' "$dir/vio.log")
      fe=$(sed -n 's/.*frontend ms per frame: median \([0-9.]*\),.*/\1/p' "$dir/vio.log")
      cpu=$(sed -n 's/.* = \([0-9.]*x\) the sequence duration.*/\1/p' "$dir/vio.log")
      ate=""
      [[ -f "$dir/eval.json" ]] && ate=$(grep -o '"ate_translation_m": {"count": [0-9]*, "rmse": [0-9.e+-]*' "$dir/eval.json" | sed 's/.*"rmse": //')
      if [[ -z "$ate" || -z "$init" ]]; then
        echo "| $seq | $seed | $path | ${init:-never} | $re | X (run failed: see vio.log) | X | $be | $fe | $cpu |"
        continue
      fi
      pct=$(awk -v a="$ate" -v p="$path" 'BEGIN { printf "%.3f", (p > 0 ? 100 * a / p : 0) }')
      mark=$(awk -v q="$pct" 'BEGIN { print (q > 10 ? "X " : "") }')
      printf "| %s | %s | %s | %s | %s | %s%.4f | %s%s | %s | %s | %s |\n" "$seq" "$seed" "$path" "$init" \
        "$re" "$mark" "$ate" "$mark" "$pct" "$be" "$fe" "$cpu"
    done
  done
} >"$out/results.md"
# Medians of ATE and % per sequence (X runs count as infinite).
{
  echo
  echo "| sequence | runs | median ATE (m) | median % of path | X |"
  echo "|---|---|---|---|---|"
  for seq in $only; do
    rows=$(grep "^| $seq |" "$out/results.md" || true)
    [[ -z "$rows" ]] && continue
    n=$(echo "$rows" | wc -l)
    x=$(echo "$rows" | awk -F'|' '$7 ~ /X/' | wc -l)
    mid=$(( (n + 1) / 2 ))
    med() { echo "$rows" | awk -F'|' -v c="$1" '{ v = $c; if (v ~ /X/) v = 1e9; print v + 0 }' |
            sort -g | sed -n "${mid}p" | awk -v f="$2" '{ if ($1 >= 1e9) print "X"; else printf f, $1 }'; }
    echo "| $seq | $n | $(med 7 %.4f) | $(med 8 %.3f) | $x |"
  done
} >>"$out/results.md"
cat "$out/results.md"
