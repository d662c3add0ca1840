#!/usr/bin/env bash
# Fault injection end to end (docs/reliability.md): mdevio_vio on a simulated sequence with one
# injected fault must finish (exit 0: initialized; never a crash or a hang, the ctest timeout
# catches those), say what happened (EXPECT: an extended regex its log must match), and keep
# the Sim(3) ATE RMSE below MAX_ATE_M.
#   vio_fault.sh MDEVIO_VIO MDEVIO_EVAL CONFIG WORK_DIR SOURCE SEED DURATION_S MAX_ATE_M EXPECT
#                [--key "name: value" ...] [mdevio_vio arguments: --fault ..., --variant ...]
# SOURCE: a simulator preset (rendered on the fly with SEED and DURATION_S) or a rendered EuRoC
# folder (DURATION_S is then the render's; SEED still seeds the faults). --key appends a line to a
# copy of CONFIG.
set -euo pipefail
[[ $# -ge 9 ]] || { sed -n '2,10p' "$0" >&2; exit 2; }
vio="$1" eval="$2" config="$3" work="$4" source="$5" seed="$6" duration="$7" max_ate="$8"
expect="$9"
shift 9
rm -rf "$work" && mkdir -p "$work"
cp "$config" "$work/config.yaml"
args=()
while [[ $# -gt 0 ]]; do
  if [[ "$1" == --key ]]; then
    [[ $# -ge 2 ]] || { echo "vio_fault: --key needs a value" >&2; exit 2; }
    printf '%s\n' "$2" >>"$work/config.yaml"
    shift 2
  else
    args+=("$1")
    shift
  fi
done
if [[ -d "$source" ]]; then
  input=(--euroc "$source" --seed "$seed")  # the seed of the faults
else
  input=(--sim "$source" --seed "$seed" --duration "$duration")
fi
status=0
"$vio" "${input[@]}" --config "$work/config.yaml" --quiet --out "$work/traj.txt" \
  --gt-out "$work/gt.txt" "${args[@]}" >"$work/vio.log" 2>&1 || status=$?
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
