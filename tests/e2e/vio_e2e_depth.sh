#!/usr/bin/env bash
# End-to-end check of a depth variant: PROGRAM (mdevio_vio or a per-variant example program)
# on a short simulated sequence with a simulated network; fails unless the Sim(3) ATE RMSE is
# below MAX_ATE_M, the depth worker delivered a usable map for at least MIN_MAP_SHARE of the
# frames, and per tracked frame at least MIN_PRIORS depth priors (r_D + r_O) reached the solve
# and MIN_MDI features were initialized by MDI in all (0 for DIFT variants: nothing to check).
#   vio_e2e_depth.sh PROGRAM MDEVIO_EVAL CONFIG WORK_DIR PRESET SEED DURATION_S NETWORK
#                    MAX_ATE_M MIN_MAP_SHARE MIN_PRIORS MIN_MDI [extra mdevio_vio args...]
set -euo pipefail
[[ $# -ge 12 ]] || { sed -n '2,8p' "$0" >&2; exit 2; }
vio="$1" eval="$2" config="$3" work="$4" preset="$5" seed="$6" duration="$7" network="$8"
max_ate="$9" min_share="${10}" min_priors="${11}" min_mdi="${12}"
shift 12
rm -rf "$work" && mkdir -p "$work"
"$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$config" --quiet \
  --depth-source "$network" --out "$work/traj.txt" --gt-out "$work/gt.txt" \
  --timing "$work/timing.txt" "$@" | tee "$work/vio.log"
"$eval" --gt "$work/gt.txt" --est "$work/traj.txt" --align sim3 --json "$work/eval.json" \
  >"$work/eval.log"
python3 - "$work/eval.json" "$work/vio.log" "$max_ate" "$min_share" "$min_priors" "$min_mdi" <<'PY'
import json, re, sys
r = json.load(open(sys.argv[1]))
log = open(sys.argv[2]).read()
ate = r["ate_translation_m"]["rmse"]
share = float(re.search(r"frames with a usable map (\d+)%", log).group(1)) / 100
m = re.search(r"r_D ([0-9.]+), r_O ([0-9.]+); MDI initialized (\d+)", log)
priors, mdi = float(m.group(1)) + float(m.group(2)), int(m.group(3))
max_ate, min_share, min_priors, min_mdi = map(float, sys.argv[3:7])
print(f"e2e depth: ATE RMSE {ate:.4f} m (bound {max_ate}), usable maps {share:.2f} (min "
      f"{min_share}), priors per frame {priors:.1f} (min {min_priors}), MDI {mdi} (min {min_mdi:.0f})")
sys.exit(0 if ate < max_ate and share >= min_share and priors >= min_priors and mdi >= min_mdi
         else 1)
PY
