#!/usr/bin/env bash
# The endurance check in short (docs/reliability.md, "Endurance"): 60 s of the 10 Hz ground
# robot; resident memory must not grow by more than MAX_GROWTH_MB over the second half.
#   endurance_short.sh MDEVIO_VIO WORK_DIR DURATION_S MAX_GROWTH_MB
set -euo pipefail
[[ $# -eq 4 ]] || { sed -n '2,4p' "$0" >&2; exit 2; }
src="$(cd "$(dirname "$0")/../.." && pwd)"
py=/usr/bin/python3
[[ -x $py ]] || py=python3  # numpy and matplotlib: Debian's python3-numpy/-matplotlib
rm -rf "$2"
"$py" "$src/scripts/endurance.py" --vio "$1" --out "$2" --duration "$3" --max-growth-mb "$4"
