#!/usr/bin/env bash
# mdevio_node against mdevio_vio on the same bag, over a ROS master on loopback: mdevio_vio --bag
# offline on make_bag_fixture.sh's mono8 bag, then rosmaster on a free port, mdevio_node, and
# mdevio_bag_replay playing the bag at RATE and recording the node's odometry, path and tf.
# Fails unless every offline pose (except those in the last 0.25 s of the IMU, which the node
# keeps waiting for) was published, at the same stamps, within MAX_DIFF_M of the offline
# position, and the path and tf agree with the odometry.
#   node_loopback.sh MDEVIO_VIO MDEVIO_NODE MDEVIO_BAG_REPLAY FIXTURE_DIR WORK_DIR RATE MAX_DIFF_M
set -euo pipefail
[[ $# -eq 7 ]] || { sed -n '2,8p' "$0" >&2; exit 2; }
vio="$1" node="$2" replay="$3" fixture="$4" work="$5" rate="$6" max_diff="$7"
rm -rf "$work" && mkdir -p "$work"
bag="$fixture/mono8.bag" config="$fixture/mono8.yaml"
"$vio" --bag "$bag" --config "$config" --quiet --out "$work/traj_offline.txt" >"$work/vio.log"

# A private master on a free loopback port; logs under the work folder.
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_IP=127.0.0.1 ROS_HOME="$work/ros_home"
unset ROS_HOSTNAME
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null || true
  done
}
trap cleanup EXIT
rosmaster --core -p "$port" >"$work/master.log" 2>&1 &
pids+=($!)
python3 - "$ROS_MASTER_URI" <<'PY'
import sys, time, xmlrpc.client
m = xmlrpc.client.ServerProxy(sys.argv[1])
for _ in range(200):
    try:
        m.getSystemState("/node_loopback"); sys.exit(0)
    except OSError:
        time.sleep(0.1)
sys.exit("rosmaster did not start")
PY
"$node" _config_file:="$config" >"$work/node.log" 2>&1 &
node_pid=$!
pids=("$node_pid" "${pids[@]}")
"$replay" --bag "$bag" --rate "$rate" --out "$work/traj_node.txt" \
  --summary "$work/summary.txt" --idle 5 | tee "$work/replay.log"
kill -INT "$node_pid"
wait "$node_pid" || { echo "mdevio_node exited with an error" >&2; cat "$work/node.log" >&2; exit 1; }
pids=("${pids[@]:1}")
python3 - "$work" "$max_diff" "$fixture" <<'PY'
import sys
work, max_diff, fixture = sys.argv[1], float(sys.argv[2]), sys.argv[3]
def load(f):
    return {round(float(r[0]) * 1e9): [float(x) for x in r[1:]]
            for r in (l.split() for l in open(f)) if r}
off, live = load(f"{work}/traj_offline.txt"), load(f"{work}/traj_node.txt")
summary = dict(l.split() for l in open(f"{work}/summary.txt"))
imu_end = max(round(float(l.split(",")[0])) for l in open(f"{fixture}/folder/mav0/imu0/data.csv")
              if l[0].isdigit())
tail_ns = 0.25e9  # the node waits for IMU up to frame + 2 max_abs_td (0.2 s) before a frame
expected = [t for t in off if t <= imu_end - tail_ns]
missing = [t for t in expected if t not in live]
extra = [t for t in live if t not in off]
common = [t for t in off if t in live]
dp = max(sum((a - b) ** 2 for a, b in zip(off[t][:3], live[t][:3])) ** 0.5 for t in common)
dq = max(min(sum((a - b) ** 2 for a, b in zip(off[t][3:], live[t][3:])),
             sum((a + b) ** 2 for a, b in zip(off[t][3:], live[t][3:]))) ** 0.5 for t in common)
print(f"node loopback: {len(live)} poses published, {len(off)} offline ({len(expected)} "
      f"expected), {len(missing)} missing, {len(extra)} not offline; largest position "
      f"difference {dp:.2e} m (bound {max_diff}), quaternion difference {dq:.2e}; path "
      f"{summary['last_path_size']} poses, tf world->body {summary['tf_world_body']}, "
      f"body->camera {summary['tf_body_camera']}, tf vs odometry {summary['max_tf_odom_diff_m']} m")
ok = not missing and not extra and dp <= max_diff and dq <= max_diff * 10
ok = ok and int(summary["last_path_size"]) == len(live) == int(summary["tf_world_body"])
ok = ok and int(summary["tf_body_camera"]) == len(live) and float(summary["max_tf_odom_diff_m"]) == 0
ok = ok and summary["odometry_frame"] == "world"
sys.exit(0 if ok else 1)
PY
