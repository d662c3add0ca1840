#!/usr/bin/env bash
# Fresh machine -> dependencies, build, the main job: what the depth priors are for.
#   Renders the first 100 s of the simulator's long_ground_10hz sequence (a ground robot at 1 m/s
#   on a 10 Hz camera, long straight stretches where monocular VIO drifts in scale), runs the
#   baseline VIO and DR+OrC+MDI (depth residuals, ordinal constraints and depth initialization
#   from the simulated stable network) on it side by side (scripts/batch.py), prints both ATEs
#   (Sim(3)) and the change, and writes the report with plots (scripts/batch_report.py). Then the
#   drop-in factor demo. Outputs go to out/demo/ (report.md, plots/, runs/, results.csv).
# Environment: MDEVIO_DEMO_SEQUENCE (default long_ground_10hz), MDEVIO_DEMO_DURATION (default
#   100 s; 0: the preset's), MDEVIO_DEMO_SEEDS (default 1), MDEVIO_DEMO_JOBS (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
BUILD_DIR=${MDEVIO_BUILD_DIR:-build}
SEQ=${MDEVIO_DEMO_SEQUENCE:-long_ground_10hz}
DURATION=${MDEVIO_DEMO_DURATION:-100}
SEEDS=${MDEVIO_DEMO_SEEDS:-1}
OUT=out/demo
echo "== baseline and DR+OrC+MDI on the simulated sequence '$SEQ' (${DURATION} s, seeds $SEEDS) =="
python3 scripts/batch.py run "$OUT" --build "$BUILD_DIR" --sequences "$SEQ" --duration "$DURATION" \
  --seeds "$SEEDS" --cases "baseline dr_orc_mdi:sim_stable" -j "${MDEVIO_DEMO_JOBS:-2}"
python3 - "$OUT/results.csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def ate(variant):
    v = [float(r["ate_sim3_m"]) if r["status"] == "ok" else float("inf")
         for r in rows if r["variant"] == variant]
    return statistics.median(v) if v else float("nan")
b, d = ate("baseline"), ate("dr_orc_mdi")
print(f"== ATE RMSE (Sim(3)), median over {len(rows) // 2} seed(s): baseline {b:.4f} m, "
      f"DR+OrC+MDI {d:.4f} m, change {100 * (d / b - 1):+.1f} % ==")
PY
if /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null; then
  /usr/bin/python3 scripts/batch_report.py "$OUT" >/dev/null && echo "report and plots: $OUT/report.md"
else
  python3 scripts/batch_report.py "$OUT" --no-plots >/dev/null && echo "report: $OUT/report.md"
fi
echo "== drop-in factor demo =="
"$BUILD_DIR/examples/factor_graph_demo"
