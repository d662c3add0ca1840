#!/usr/bin/env bash
# Fresh machine -> dependencies, build, the main job:
#   the baseline VIO (mdevio_vio) on the simulator's rich_handheld sequence, generated on the fly
#   (25 s, 752x480 at 20 Hz, IMU at 200 Hz), then ATE after Sim(3) alignment against its ground
#   truth, then the drop-in factor demo. Outputs go to out/demo/.
# Environment: MDEVIO_DEMO_SEQUENCE (default rich_handheld), MDEVIO_DEMO_SEED (default 1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
BUILD_DIR=${MDEVIO_BUILD_DIR:-build}
SEQ=${MDEVIO_DEMO_SEQUENCE:-rich_handheld}
SEED=${MDEVIO_DEMO_SEED:-1}
OUT=out/demo
mkdir -p "$OUT"
echo "== mdevio_vio on the simulated sequence '$SEQ' (seed $SEED), rendered on the fly =="
"$BUILD_DIR/examples/vio/mdevio_vio" --sim "$SEQ" --seed "$SEED" --config config/sim_default.yaml \
  --out "$OUT/trajectory.txt" --gt-out "$OUT/groundtruth.txt" --timing "$OUT/timing.txt"
echo "== ATE / RPE =="
"$BUILD_DIR/evaluation/mdevio_eval" --gt "$OUT/groundtruth.txt" --est "$OUT/trajectory.txt" \
  --align sim3 --json "$OUT/ate.json"
if /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null; then
  /usr/bin/python3 scripts/plot_trajectory.py --gt "$OUT/groundtruth.txt" --est "$OUT/trajectory.txt" \
    --out "$OUT/trajectory.png" && echo "plot: $OUT/trajectory.png"
fi
echo "== drop-in factor demo =="
"$BUILD_DIR/examples/factor_graph_demo"
