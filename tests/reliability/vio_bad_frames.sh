#!/usr/bin/env bash
# Bad frames in a dataset folder (docs/reliability.md): a simulated EuRoC folder where one image
# is not a PNG any more and another has the wrong size. The reader checks only the first image
# up front; mdevio_vio must skip both frames with a warning naming the file, count them in the
# summary and finish normally with a trajectory.
#   vio_bad_frames.sh MDEVIO_SIMULATE MDEVIO_VIO CONFIG WORK_DIR
set -euo pipefail
[[ $# -eq 4 ]] || { sed -n '2,6p' "$0" >&2; exit 2; }
sim="$1" vio="$2" config="$3" work="$4"
rm -rf "$work" && mkdir -p "$work"
"$sim" --sequence rich_handheld --seed 1 --duration 6 --out "$work/seq" --no-networks --no-depth \
  >"$work/sim.log"
imgs=("$work"/seq/mav0/cam0/data/*.png)
corrupt="${imgs[40]}" small="${imgs[60]}"
printf 'not a png' >"$corrupt"
python3 - "$small" <<'PY'
import struct, sys, zlib
# A valid 8x8 grey PNG, written without any imaging library.
w = h = 8
raw = b''.join(b'\x00' + bytes([128] * w) for _ in range(h))
def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d))
png = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 0, 0, 0, 0)) +
       chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
open(sys.argv[1], 'wb').write(png)
PY
status=0
"$vio" --euroc "$work/seq" --config "$config" --quiet --out "$work/traj.txt" >"$work/vio.log" 2>&1 ||
  status=$?
cat "$work/vio.log"
[[ $status -eq 0 ]] || { echo "vio_bad_frames: exit $status" >&2; exit 1; }
grep -q "frame skipped: $corrupt: not a PNG" "$work/vio.log" ||
  { echo "vio_bad_frames: no warning naming $corrupt" >&2; exit 1; }
grep -q "frame skipped: .*$(basename "$small")" "$work/vio.log" ||
  { echo "vio_bad_frames: no warning naming $small" >&2; exit 1; }
grep -q "2 frames skipped: image unreadable or of the wrong size" "$work/vio.log" ||
  { echo "vio_bad_frames: the summary does not count 2 skipped frames" >&2; exit 1; }
[[ $(wc -l <"$work/traj.txt") -gt 50 ]] || { echo "vio_bad_frames: trajectory too short" >&2; exit 1; }
echo "vio_bad_frames: both frames skipped and named, $(wc -l <"$work/traj.txt") poses"
