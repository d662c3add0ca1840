#!/usr/bin/env bash
# Real EuRoC data through a bag: ../shared/data/euroc_micro (95 frames of V1_01_easy, the real
# 752x480 images and the full 200 Hz IMU) as a bag in EuRoC's bag layout, then mdevio_vio on the
# bag and on the folder with config/euroc_mono.yaml (VINS-Mono's EuRoC camera values). The
# platform barely moves in these frames, so neither run initializes (exit code 2); the check is
# that both saw the same frames and tracked the same number of features on each. Exits 77
# (skipped) when the data is absent.
#   vio_bag_euroc_micro.sh MDEVIO_VIO MDEVIO_EUROC_TO_BAG CONFIG DATA_DIR WORK_DIR
set -euo pipefail
[[ $# -eq 5 ]] || { sed -n '2,9p' "$0" >&2; exit 2; }
vio="$1" to_bag="$2" config="$3" data="$4" work="$5"
[[ -d "$data/mav0" ]] || { echo "skipped: $data absent"; exit 77; }
rm -rf "$work" && mkdir -p "$work"
"$to_bag" --euroc "$data" --bag "$work/V1_01_micro.bag"
for input in "--euroc $data" "--bag $work/V1_01_micro.bag"; do
  name=${input%% *}; name=${name#--}
  rc=0
  # shellcheck disable=SC2086
  "$vio" $input --config "$config" --quiet --out "$work/traj_$name.txt" \
    --timing "$work/timing_$name.txt" >"$work/vio_$name.log" || rc=$?
  [[ $rc -eq 0 || $rc -eq 2 ]] || { cat "$work/vio_$name.log"; exit 1; }
done
python3 - "$work" <<'PY'
import sys
work = sys.argv[1]
def cols(f):  # t_ns, features, status of each estimator frame
    return [(r[0], r[5], r[7]) for r in (l.split() for l in open(f) if not l.startswith("#"))]
a, b = cols(f"{work}/timing_euroc.txt"), cols(f"{work}/timing_bag.txt")
tracked = [l for l in open(f"{work}/vio_bag.log") if "frames tracked" in l]
print(f"euroc_micro bag: {len(b)} estimator frames (folder {len(a)}), features per frame "
      f"{'identical' if a == b else 'DIFFERENT'}; {tracked[0].strip() if tracked else ''}")
sys.exit(0 if a == b and len(a) > 40 else 1)
PY
