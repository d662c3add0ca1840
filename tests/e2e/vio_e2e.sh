#!/usr/bin/env bash
# End-to-end check of the VIO: mdevio_vio on a short simulated sequence, mdevio_eval on its
# trajectory; fails unless the Sim(3) ATE RMSE is below MAX_ATE_M, the trajectory covers at
# least MIN_COVERAGE of the ground-truth duration, and there were at most MAX_REINITS
# re-initializations, and (these sequences have no fault) the IMU consistency monitor never
# said IMU and vision disagree.
#   vio_e2e.sh MDEVIO_VIO MDEVIO_EVAL CONFIG WORK_DIR PRESET SEED DURATION_S MAX_ATE_M
#              MIN_COVERAGE MAX_REINITS
set -euo pipefail
[[ $# -eq 10 ]] || { sed -n '2,7p' "$0" >&2; exit 2; }
vio="$1" eval="$2" config="$3" work="$4" preset="$5" seed="$6" duration="$7" max_ate="$8"
min_cov="$9" max_reinits="${10}"
rm -rf "$work" && mkdir -p "$work"
"$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$config" --quiet \
  --out "$work/traj.txt" --gt-out "$work/gt.txt" --timing "$work/timing.txt" | tee "$work/vio.log"
"$eval" --gt "$work/gt.txt" --est "$work/traj.txt" --align sim3 --json "$work/eval.json" \
  >"$work/eval.log"
reinits=$(sed -n 's/.*re-initializations: \([0-9]*\).*/\1/p' "$work/vio.log")
if grep -q "warning: IMU and vision disagree" "$work/vio.log"; then
  echo "e2e: the IMU consistency monitor fired on a sequence without a fault" >&2
  exit 1
fi
python3 - "$work/eval.json" "$max_ate" "$min_cov" "$reinits" "$max_reinits" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
ate, cov = r["ate_translation_m"]["rmse"], r["coverage"]
max_ate, min_cov = float(sys.argv[2]), float(sys.argv[3])
reinits, max_reinits = int(sys.argv[4]), int(sys.argv[5])
print(f"e2e: ATE RMSE {ate:.4f} m (bound {max_ate}), coverage {cov:.3f} (min {min_cov}), "
      f"re-initializations {reinits} (max {max_reinits})")
sys.exit(0 if ate < max_ate and cov >= min_cov and reinits <= max_reinits else 1)
PY
