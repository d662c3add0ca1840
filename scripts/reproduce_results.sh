#!/usr/bin/env bash
# One command for the tables and plots of docs/RESULTS.md, from scratch: every simulator suite
# preset x the batch runner's default cases (the seven variants; the stable network for all of
# them, the flicker network for the four backend variants, with the variance gate and without it
# for DR+MDI and DR+OrC+MDI, and the paper's gate, on r_D only, for the MDI variants) x the
# seeds, then the report.
#
#   scripts/reproduce_results.sh OUT [--seeds 1-5] [-j 2] [other scripts/batch.py run options]
#
# Writes OUT/results.csv (one row per run), OUT/report.md (tables like the paper's Tables 2 and
# 3, scale, re-initializations, timing) and OUT/plots/. Resumable: run it again after an
# interruption and finished runs are kept. Seeds 1-5 over the nine presets are 945 runs, about
# 7 hours of this project's 2-core machine (docs/RESULTS.md gives the measured parts).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || "$1" == -* ]]; then
  sed -n '2,12p' "$0"
  exit 2
fi
out="$1"
shift
args=("$@")
[[ " ${args[*]-} " == *" --seeds "* || " ${args[*]-} " == *" --seeds="* ]] || args+=(--seeds 1-5)
[[ -x "${MDEVIO_BUILD_DIR:-build}/examples/vio/mdevio_vio" ]] || bash scripts/build.sh
python3 scripts/batch.py run "$out" "${args[@]}"
/usr/bin/python3 scripts/batch_report.py "$out"
echo "reproduce_results.sh: tables in $out/report.md, one row per run in $out/results.csv"
