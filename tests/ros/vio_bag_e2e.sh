#!/usr/bin/env bash
# mdevio_vio --bag against the same sequence from a folder (make_bag_fixture.sh wrote both, and
# the folder's run); mdevio_eval scores both against the ground truth. Fails unless the bag's
# Sim(3) ATE RMSE is below MAX_ATE_M and within MAX_ATE_DIFF_M of the folder's, and both
# trajectories have the same number of poses; MAX_ATE_DIFF_M 0 requires identical trajectory
# files.
#   vio_bag_e2e.sh MDEVIO_VIO MDEVIO_EVAL FIXTURE_DIR BAG_NAME WORK_DIR MAX_ATE_M MAX_ATE_DIFF_M
set -euo pipefail
[[ $# -eq 7 ]] || { sed -n '2,8p' "$0" >&2; exit 2; }
vio="$1" eval="$2" fixture="$3" name="$4" work="$5" max_ate="$6" max_diff="$7"
rm -rf "$work" && mkdir -p "$work"
"$vio" --bag "$fixture/$name.bag" --config "$fixture/$name.yaml" --quiet \
  --out "$work/traj_bag.txt" | tee "$work/vio_bag.log"
cp "$fixture/traj_folder.txt" "$work/traj_folder.txt"
for s in folder bag; do
  "$eval" --gt "$fixture/gt.txt" --est "$work/traj_$s.txt" --align sim3 \
    --json "$work/eval_$s.json" >"$work/eval_$s.log"
done
python3 - "$work" "$max_ate" "$max_diff" <<'PY'
import json, sys
work, max_ate, max_diff = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
ate = {s: json.load(open(f"{work}/eval_{s}.json"))["ate_translation_m"]["rmse"]
       for s in ("folder", "bag")}
rows = {s: [l.split() for l in open(f"{work}/traj_{s}.txt") if l.strip()] for s in ate}
same_stamps = [a[0] for a in rows["folder"]] == [b[0] for b in rows["bag"]]
dp = max((sum((float(x) - float(y)) ** 2 for x, y in zip(a[1:4], b[1:4])) ** 0.5
          for a, b in zip(rows["folder"], rows["bag"])), default=float("inf"))
identical = rows["folder"] == rows["bag"]
print(f"bag e2e: ATE RMSE bag {ate['bag']:.5f} m, folder {ate['folder']:.5f} m (difference "
      f"{abs(ate['bag'] - ate['folder']):.2e}, bound {max_diff}; ATE bound {max_ate}); poses "
      f"{len(rows['bag'])} / {len(rows['folder'])}, same stamps {same_stamps}, largest position "
      f"difference {dp:.2e} m, identical files {identical}")
ok = ate["bag"] < max_ate and abs(ate["bag"] - ate["folder"]) <= max_diff
ok = ok and len(rows["bag"]) == len(rows["folder"]) and (max_diff > 0 or identical)
sys.exit(0 if ok else 1)
PY
