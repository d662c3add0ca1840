#!/usr/bin/env bash
# Fault injection end to end (docs/reliability.md): mdevio_vio on a simulated sequence with one
# injected fault must finish (exit 0: initialized; never a crash or a hang, the ctest timeout
# catches those), say what happened (EXPECT: an extended regex its log must match), and keep
# the Sim(3) ATE RMSE below MAX_ATE_M.
#   vio_fault.sh MDEVIO_VIO MDEVIO_EVAL CONFIG WORK_DIR PRESET SEED DURATION_S MAX_ATE_M EXPECT
#                [mdevio_vio arguments: --fault ..., --variant ...]
set -euo pipefail
[[ $# -ge 9 ]] || { sed -n '2,7p' "$0" >&2; exit 2; }
vio="$1" eval="$2" config="$3" work="$4" preset="$5" seed="$6" duration="$7" max_ate="$8"
expect="$9"
shift 9
rm -rf "$work" && mkdir -p "$work"
status=0
"$vio" --sim "$preset" --seed "$seed" --duration "$duration" --config "$config" --quiet \
  --out "$work/traj.txt" --gt-out "$work/gt.txt" "$@" >"$work/vio.log" 2>&1 || status=$?
cat "$work/vio.log"
if [[ $status -ne 0 ]]; then
  echo "vio_fault: mdevio_vio exited with $status" >&2
  exit 1
fi
if ! grep -Eq -- "$expect" "$work/vio.log"; then
  echo "vio_fault: the log does not say '$expect'" >&2
  exit 1
fi
"$eval" --gt "$work/gt.txt" --est "$work/traj.txt" --align sim3 --json "$work/eval.json" \
  >"$work/eval.log"
python3 - "$work/eval.json" "$max_ate" <<'PY'
import json, sys
ate = json.load(open(sys.argv[1]))["ate_translation_m"]["rmse"]
print(f"vio_fault: ATE RMSE {ate:.4f} m (bound {sys.argv[2]})")
sys.exit(0 if ate < float(sys.argv[2]) else 1)
PY
