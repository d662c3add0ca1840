#!/usr/bin/env bash
# End-to-end check of the VIO: mdevio_vio on a short simulated sequence, mdevio_eval on its
# trajectory; fails unless the Sim(3) ATE RMSE is below MAX_ATE_M and the trajectory covers at
# least MIN_COVERAGE of the ground-truth duration.
#   vio_e2e.sh MDEVIO_VIO MDEVIO_EVAL CONFIG WORK_DIR PRESET SEED DURATION_S MAX_ATE_M MIN_COVERAGE
set -euo pipefail
[[ $# -eq 9 ]] || { sed -n '2,5p' "$0" >&2; exit 2; }
vio="$1" eval="$2" config="$3" work="$4" preset="$5" seed="$6" duration="$7" max_ate="$8"
min_cov="$9"
rm -rf "$work" && mkdir -p "$work"
"$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$config" --quiet \
  --out "$work/traj.txt" --gt-out "$work/gt.txt" --timing "$work/timing.txt" | tee "$work/vio.log"
"$eval" --gt "$work/gt.txt" --est "$work/traj.txt" --align sim3 --json "$work/eval.json" \
  >"$work/eval.log"
python3 - "$work/eval.json" "$max_ate" "$min_cov" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
ate, cov = r["ate_translation_m"]["rmse"], r["coverage"]
max_ate, min_cov = float(sys.argv[2]), float(sys.argv[3])
print(f"e2e: ATE RMSE {ate:.4f} m (bound {max_ate}), coverage {cov:.3f} (min {min_cov})")
sys.exit(0 if ate < max_ate and cov >= min_cov else 1)
PY
