#!/usr/bin/env bash
# scripts/batch.py and scripts/batch_report.py on a tiny batch (3 s of the textured room, the
# baseline and DR+MDI with the stable network, seeds 1-2): every run gives a CSV row with
# status ok, an ATE below MAX_ATE_M, finite scale errors at both ends and depth priors for the
# depth case; a second invocation redoes nothing and leaves the CSV as it was; the report holds
# the ATE table with both cases.
#   batch_e2e.sh BUILD_DIR WORK_DIR MAX_ATE_M
set -euo pipefail
[[ $# -eq 3 ]] || { sed -n '2,7p' "$0" >&2; exit 2; }
build="$1" work="$2" max_ate="$3"
src="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$work"
args=(--build "$build" --sequences rich_handheld --cases "baseline dr_mdi:sim_stable"
      --seeds 1-2 --duration 3 -j 2)
python3 "$src/scripts/batch.py" run "$work" "${args[@]}"
cp "$work/results.csv" "$work/first.csv"
python3 "$src/scripts/batch.py" run "$work" "${args[@]}" 2>&1 | tee "$work/second.log"
grep -q "4 runs (0 to do)" "$work/second.log" || { echo "second run redid work" >&2; exit 1; }
cmp "$work/first.csv" "$work/results.csv"
[[ -z "$(find "$work/_render" -mindepth 1 -maxdepth 1 -type d)" ]] ||
  { echo "renders not removed: $(ls "$work/_render")" >&2; exit 1; }
python3 "$src/scripts/batch_report.py" "$work" --no-plots >/dev/null
python3 - "$work/results.csv" "$work/report.md" "$max_ate" <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, f"{len(rows)} rows, expected 4"
for r in rows:
    name = f"{r['variant']}:{r['network']} seed {r['seed']}"
    assert r["status"] == "ok" and r["diverged"] == "0", f"{name}: {r['status']}"
    ate = float(r["ate_sim3_m"])
    assert ate < float(sys.argv[3]), f"{name}: ATE {ate} above {sys.argv[3]}"
    for k in ("scale_err_init", "scale_err_end", "ate_se3_m", "realtime_factor"):
        assert math.isfinite(float(r[k])), f"{name}: {k} = {r[k]!r}"
    if r["variant"] == "dr_mdi":
        assert float(r["usable_map_share"]) > 0.9, f"{name}: maps {r['usable_map_share']}"
        assert int(r["mdi_features"]) > 0, f"{name}: no MDI features"
    print(f"batch e2e: {name}: ATE {ate:.4f} m, scale error init {float(r['scale_err_init']):+.4f}")
report = open(sys.argv[2]).read()
assert "| baseline |" in report and "| dr_mdi:sim_stable |" in report, "report lacks the table"
PY
