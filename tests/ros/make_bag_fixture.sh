#!/usr/bin/env bash
# The ROS tests' shared data (ctest fixture ros_bag_data): a simulated sequence as a EuRoC
# folder, the same sequence as two ROS 1 bags (mono8 sensor_msgs/Image on /cam0/image_raw; jpeg
# sensor_msgs/CompressedImage on /cam0/image_raw/compressed) with their configurations, and
# mdevio_vio's run on the folder with the ground truth.
#   make_bag_fixture.sh MDEVIO_VIO MDEVIO_SIMULATE MDEVIO_EUROC_TO_BAG CONFIG DIR PRESET SEED
#                       DURATION_S
set -euo pipefail
[[ $# -eq 8 ]] || { sed -n '2,7p' "$0" >&2; exit 2; }
vio="$1" simulate="$2" to_bag="$3" config="$4" dir="$5" preset="$6" seed="$7" duration="$8"
rm -rf "$dir" && mkdir -p "$dir"
"$simulate" --sequence "$preset" --seed "$seed" --duration "$duration" --out "$dir/folder" \
  --no-networks --no-depth >"$dir/simulate.log" 2>&1
"$to_bag" --euroc "$dir/folder" --bag "$dir/mono8.bag" --format mono8 \
  --config-in "$config" --config-out "$dir/mono8.yaml"
"$to_bag" --euroc "$dir/folder" --bag "$dir/jpeg.bag" --format jpeg --jpeg-quality 95 \
  --image-topic /cam0/image_raw/compressed --config-in "$config" --config-out "$dir/jpeg.yaml"
"$vio" --euroc "$dir/folder" --config "$config" --quiet --out "$dir/traj_folder.txt" \
  --gt-out "$dir/gt.txt" >"$dir/vio_folder.log"
echo "fixture: $(wc -l <"$dir/traj_folder.txt") poses from the folder"
