#!/usr/bin/env bash
# VINS-Mono as an evaluation peer on the simulator suite (GitHub issue 14). Not part of the
# product, the CMake build or CI: it drives the ROS-free VINS-Mono driver kept in
# ../shared/peers/vins_mono (sources and build live outside this repository; see the README
# there and docs/vins_mono_peer.md).
#
#   scripts/vins_mono_peer.sh config SEQ_DIR OUT.yaml [--noise sensor|stock] [--g-norm G]
#                                    [--max-solver-time S]
#   scripts/vins_mono_peer.sh run    SEQ_DIR RUN_DIR  [config options]
#   scripts/vins_mono_peer.sh suite  OUT_DIR [--seeds "1 2 3 4 5"] [--only "seq ..."]
#                                    [--work DIR] [--keep] [--retry-failed] [config options]
#   scripts/vins_mono_peer.sh table  OUT_DIR [--seeds "..."] [--only "..."]
#
# config: a VINS-Mono yaml for a EuRoC-layout folder: the peer's euroc_config_noros.yaml with
#   the camera (mav0/cam0/sensor.yaml: resolution, intrinsics, radial-tangential distortion),
#   the camera-in-IMU extrinsic (T_BS of cam0 relative to T_BS of imu0) and, with --noise sensor
#   (default), the IMU noise of mav0/imu0/sensor.yaml in VINS-Mono's discrete convention:
#   acc_n = accelerometer_noise_density * sqrt(rate_hz), same for gyr_n, acc_w, gyr_w
#   (docs/vins_mono_peer.md derives it). --noise stock keeps the upstream EuRoC values.
#   g_norm: |gravity_w| of mav0/simulation.yaml when present (simulator folders), else the
#   template's; --g-norm G overrides. --max-solver-time S replaces the stock 0.04 s: that cap is
#   wall-clock time inside Ceres, so on a loaded machine the stock value makes results depend on
#   the load; a large S (e.g. 10) leaves only max_num_iterations (8) and makes runs repeatable.
# run: one sequence folder -> RUN_DIR/{vins.yaml, traj.txt, timing.txt, vins.log, gt.txt,
#   eval.json, eval.log, time.txt}.
# suite: per (seed, sequence), seeds outer: renders the sequence (images + IMU only) with
#   mdevio_simulate into --work (default OUT_DIR/_sequences), runs and evaluates it, deletes the
#   rendered folder (unless --keep), then writes OUT_DIR/vins_mono.md. Resumable: a run whose
#   eval.json (or, for a failed run, "done" marker) exists is skipped; --retry-failed redoes
#   failed runs.
# env: VINS_BUILD_DIR (folder with vins_euroc) or VINS_EUROC_BIN; MDEVIO_BUILD_DIR (default
#   build/); MDEVIO_SHARED_DATA (default ../shared/data, for euroc_mav). All heavy steps run
#   under `nice -n ${NICE:-19}`, single-threaded.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
peer="${VINS_PEER_DIR:-$repo/../shared/peers/vins_mono}"
build="${MDEVIO_BUILD_DIR:-$repo/build}"
shared_data="${MDEVIO_SHARED_DATA:-$repo/../shared/data}"
nice_cmd=(nice -n "${NICE:-19}")
suite_all="rich_handheld lowtex_corridor ground_street fast_stairwell long_ground_10hz blank_walls gentle_start dim_fast_blur euroc_mav"

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 2; }
die() { echo "vins_mono_peer.sh: $*" >&2; exit 1; }

# ---------------------------------------------------------------------------------------------
# config SEQ_DIR OUT.yaml [--noise sensor|stock] [--g-norm G]
write_config() {
  local seq="$1" out="$2"
  shift 2
  local noise=sensor g_norm=auto max_solver_time=stock
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --noise) noise="$2"; shift 2 ;;
      --g-norm) g_norm="$2"; shift 2 ;;
      --max-solver-time) max_solver_time="$2"; shift 2 ;;
      *) die "config: unknown option $1" ;;
    esac
  done
  [[ "$noise" == sensor || "$noise" == stock ]] || die "--noise must be sensor or stock"
  local template="$peer/euroc_config_noros.yaml"
  [[ -f "$template" ]] || die "missing $template"
  [[ -f "$seq/mav0/cam0/sensor.yaml" && -f "$seq/mav0/imu0/sensor.yaml" ]] ||
    die "$seq: no mav0/cam0/sensor.yaml or mav0/imu0/sensor.yaml"
  mkdir -p "$(dirname "$out")"
  python3 - "$template" "$seq/mav0/cam0/sensor.yaml" "$seq/mav0/imu0/sensor.yaml" "$out" \
    "$noise" "$g_norm" "$seq/mav0/simulation.yaml" "$max_solver_time" <<'PY'
import math, os, re, sys

template, cam_yaml, imu_yaml, out, noise, g_norm, sim_yaml, max_solver_time = sys.argv[1:9]

def text(path):
    with open(path) as f:
        return f.read()

def strip_comments(s):
    return "\n".join(line.split("#", 1)[0] for line in s.splitlines())

def numbers(s):
    return [float(x) for x in s.replace(",", " ").split()]

def scalar(s, key, path):
    m = re.search(r"^\s*" + key + r"\s*:\s*([^\s]+)", s, re.M)
    if not m:
        sys.exit(f"{path}: no '{key}'")
    return m.group(1).strip("'\"")

def vector(s, key, path, n):
    m = re.search(r"^\s*" + key + r"\s*:\s*\[(.*?)\]", s, re.M | re.S)
    if not m:
        sys.exit(f"{path}: no '{key}: [...]'")
    v = numbers(m.group(1))
    if len(v) != n:
        sys.exit(f"{path}: '{key}' has {len(v)} values, expected {n}")
    return v

def matrix4(s, path):
    m = re.search(r"^T_BS\s*:.*?data\s*:\s*\[(.*?)\]", s, re.M | re.S)
    if not m:
        return [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    v = numbers(m.group(1))
    if len(v) != 16:
        sys.exit(f"{path}: T_BS data has {len(v)} values, expected 16")
    return [v[4 * i:4 * i + 4] for i in range(4)]

def inverse_rigid(T):
    R = [[T[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(R[i][k] * T[k][3] for k in range(3)) for i in range(3)]
    return [R[i] + [t[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]

def mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(4)) for j in range(4)] for i in range(4)]

cam = strip_comments(text(cam_yaml))
imu = strip_comments(text(imu_yaml))
model = scalar(cam, "camera_model", cam_yaml)
if model != "pinhole":
    sys.exit(f"{cam_yaml}: camera_model {model}: only pinhole is converted")
dist_model = scalar(cam, "distortion_model", cam_yaml)
if dist_model not in ("radial-tangential", "radtan"):
    sys.exit(f"{cam_yaml}: distortion_model {dist_model}: only radial-tangential is converted")
width, height = (int(x) for x in vector(cam, "resolution", cam_yaml, 2))
fx, fy, cx, cy = vector(cam, "intrinsics", cam_yaml, 4)
k1, k2, p1, p2 = vector(cam, "distortion_coefficients", cam_yaml, 4)
# Body frame B of the EuRoC files; VINS-Mono's body is the IMU: T_I_C = T_B_I^-1 T_B_C.
T_i_c = mul(inverse_rigid(matrix4(imu, imu_yaml)), matrix4(cam, cam_yaml))
rate = float(scalar(imu, "rate_hz", imu_yaml))
# VINS-Mono adds n^2 per IMU sample (integration_base.h, noise matrix times V with V ~ dt), so
# its acc_n/gyr_n are per-sample standard deviations of the white noise and acc_w/gyr_w the
# per-sample std of the bias-derivative noise: density / sqrt(dt) = density * sqrt(rate).
per_sample = math.sqrt(rate)
imu_noise = {
    "acc_n": float(scalar(imu, "accelerometer_noise_density", imu_yaml)) * per_sample,
    "gyr_n": float(scalar(imu, "gyroscope_noise_density", imu_yaml)) * per_sample,
    "acc_w": float(scalar(imu, "accelerometer_random_walk", imu_yaml)) * per_sample,
    "gyr_w": float(scalar(imu, "gyroscope_random_walk", imu_yaml)) * per_sample,
}

# Gravity: the simulator states it in mav0/simulation.yaml (gravity_w); a EuRoC folder has no
# such file and keeps the template's value.
g_source = "--g-norm"
if g_norm == "auto":
    g_norm, g_source = None, "template"
    if os.path.exists(sim_yaml):
        sim = strip_comments(text(sim_yaml))
        if re.search(r"^\s*gravity_w\s*:", sim, re.M):
            g = vector(sim, "gravity_w", sim_yaml, 3)
            g_norm, g_source = f"{math.sqrt(sum(x * x for x in g)):.9g}", "simulation.yaml gravity_w"

values = {
    "image_width": str(width), "image_height": str(height),
    "k1": f"{k1:.9g}", "k2": f"{k2:.9g}", "p1": f"{p1:.9g}", "p2": f"{p2:.9g}",
    "fx": f"{fx:.9g}", "fy": f"{fy:.9g}", "cx": f"{cx:.9g}", "cy": f"{cy:.9g}",
}
if g_norm is not None:
    values["g_norm"] = g_norm
if max_solver_time != "stock":
    values["max_solver_time"] = f"{float(max_solver_time):g}"
if noise == "sensor":
    values.update({k: f"{v:.6g}" for k, v in imu_noise.items()})
rot = [f"{T_i_c[i][j]:.12g}" for i in range(3) for j in range(3)]
trans = [f"{T_i_c[i][3]:.12g}" for i in range(3)]
matrices = {
    "extrinsicRotation": "[" + ", ".join(rot[0:3]) + ",\n           " + ", ".join(rot[3:6]) +
                         ",\n           " + ", ".join(rot[6:9]) + "]",
    "extrinsicTranslation": "[" + ", ".join(trans) + "]",
}

lines = text(template).splitlines()
done, result, i = set(), [], 0
while i < len(lines):
    line = lines[i]
    m = re.match(r"^(\s*)([A-Za-z_0-9]+)(\s*:\s*)([^#]*?)(\s*#.*)?$", line)
    key = m.group(2) if m else None
    if key in values and m.group(4) and not m.group(4).startswith("!!"):
        result.append(f"{m.group(1)}{key}{m.group(3)}{values[key]}{m.group(5) or ''}")
        done.add(key)
        i += 1
        continue
    if key in matrices:
        result.append(line)
        i += 1
        while i < len(lines) and not re.match(r"^\s*data\s*:", lines[i]):
            result.append(lines[i])
            i += 1
        if i == len(lines):
            sys.exit(f"{template}: no data for {key}")
        indent = re.match(r"^(\s*)", lines[i]).group(1)
        while "]" not in lines[i]:
            i += 1
        result.append(f"{indent}data: {matrices[key]}")
        done.add(key)
        i += 1
        continue
    result.append(line)
    i += 1
missing = (set(values) | set(matrices)) - done
if missing:
    sys.exit(f"{template}: keys not found: {sorted(missing)}")
header = (f"# written by scripts/vins_mono_peer.sh config from {cam_yaml} and {imu_yaml}\n"
          f"# IMU noise: {noise}" +
          (" (EuRoC densities x sqrt(rate_hz " + f"{rate:g}" + "))" if noise == "sensor" else
           " (upstream EuRoC values)") + f"; g_norm from {g_source}" +
          (f"; max_solver_time {max_solver_time} s" if max_solver_time != "stock" else "") + "\n")
with open(out, "w") as f:
    f.write(lines[0] + "\n" + header + "\n".join(result[1:]) + "\n")
PY
}

# ---------------------------------------------------------------------------------------------
vins_bin() {
  local bin="${VINS_EUROC_BIN:-}"
  [[ -z "$bin" && -n "${VINS_BUILD_DIR:-}" ]] && bin="$VINS_BUILD_DIR/vins_euroc"
  [[ -n "$bin" && -x "$bin" ]] || die "vins_euroc not found: set VINS_BUILD_DIR (or VINS_EUROC_BIN)"
  echo "$bin"
}

# EuRoC state_groundtruth csv (t_ns, p, q_wxyz, ...) -> TUM (t_s x y z qx qy qz qw); the time is
# rewritten as a decimal string (t_ns ~ 1e18 does not fit a double exactly).
gt_to_tum() {
  awk -F, '!/^#/ && NF >= 8 {
      t = $1; gsub(/ /, "", t); n = length(t)
      s = (n > 9 ? substr(t, 1, n - 9) : "0") "." substr(sprintf("%09d", 0) t, n + 1, 9)
      printf "%s %s %s %s %s %s %s %s\n", s, $2, $3, $4, $6, $7, $8, $5 }' "$1"
}

# run SEQ_DIR RUN_DIR [config options]
run_one() {
  local seq="$1" dir="$2"
  shift 2
  local bin
  bin="$(vins_bin)"
  mkdir -p "$dir"
  dir="$(cd "$dir" && pwd)"
  write_config "$seq" "$dir/vins.yaml" "$@"
  gt_to_tum "$seq/mav0/state_groundtruth_estimate0/data.csv" >"$dir/gt.txt"
  rm -f "$dir/traj.txt" "$dir/timing.txt" "$dir/eval.json"
  cat /proc/loadavg >"$dir/load_before.txt"
  local rc=0
  VINS_EUROC_BIN="$bin" "${nice_cmd[@]}" /usr/bin/time -f "%e %U %S %M" -o "$dir/time.txt" \
    bash "$peer/run_vins_euroc.sh" "$seq" "$dir/vins.yaml" "$dir/traj.txt" "$dir/timing.txt" \
    >"$dir/vins.log" 2>&1 || rc=$?
  echo "$rc" >"$dir/rc"
  rm -rf "$dir/vins_output"
  if [[ $rc -eq 0 && -s "$dir/traj.txt" ]]; then
    "${nice_cmd[@]}" "$build/evaluation/mdevio_eval" --gt "$dir/gt.txt" --est "$dir/traj.txt" \
      --align sim3 --json "$dir/eval.json" >"$dir/eval.log" 2>&1 || echo "eval failed" >>"$dir/eval.log"
  fi
}

# ---------------------------------------------------------------------------------------------
write_table() {
  local out="$1" seeds="$2" only="$3" md="$1/vins_mono.md"
  {
    echo "| sequence | seed | path (m) | first pose (s) | poses | coverage | failures / restarts | ATE RMSE (m) | % of path | scale | estimator mean (ms) | wall (s) | CPU user+sys (s) | CPU / duration |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    for seq in $only; do
      for seed in $seeds; do
        local dir="$out/${seq}_s${seed}"
        [[ -f "$dir/rc" ]] || continue   # not run yet, or still running
        local path dur first poses cov fr ate scale est wall cpu ratio
        path=$(awk '{ if (n++) d += sqrt(($2-x)^2 + ($3-y)^2 + ($4-z)^2); x=$2; y=$3; z=$4 }
                    END { printf "%.1f", d }' "$dir/gt.txt" 2>/dev/null || echo 0)
        dur=$(awk 'NR == 1 { a = $1 } { b = $1 } END { printf "%.3f", b - a }' "$dir/gt.txt" 2>/dev/null || echo 0)
        first=$(awk 'NR == FNR { if (!g) g = $1; next } { printf "%.2f", $1 - g; exit }' \
                "$dir/gt.txt" "$dir/traj.txt" 2>/dev/null || true)
        poses=$(sed -n 's/.* poses \([0-9]*\), failures.*/\1/p' "$dir/vins.log" 2>/dev/null || true)
        fr=$(sed -n 's/.*failures \([0-9]*\), restarts \([0-9]*\).*/\1 \/ \2/p' "$dir/vins.log" 2>/dev/null || true)
        est=$(sed -n 's/.*mean estimator \([0-9.]*\) ms.*/\1/p' "$dir/vins.log" 2>/dev/null || true)
        wall=""; cpu=""; ratio=""
        if [[ -s "$dir/time.txt" ]]; then
          read -r wall u s _ < <(tail -n 1 "$dir/time.txt")
          cpu=$(awk -v u="$u" -v s="$s" 'BEGIN { printf "%.1f", u + s }')
          ratio=$(awk -v c="$cpu" -v d="$dur" 'BEGIN { printf "%.2fx", (d > 0 ? c / d : 0) }')
        fi
        ate=""; cov=""; scale=""
        if [[ -f "$dir/eval.json" ]]; then
          ate=$(grep -o '"ate_translation_m": {"count": [0-9]*, "rmse": [0-9.e+-]*' "$dir/eval.json" | sed 's/.*"rmse": //')
          cov=$(grep -o '"coverage": [0-9.e+-]*' "$dir/eval.json" | head -n 1 | awk '{ printf "%.0f%%", 100 * $2 }')
          scale=$(grep -o '"scale": [0-9.e+-]*' "$dir/eval.json" | head -n 1 | awk '{ printf "%.4f", $2 }')
        fi
        if [[ -z "$ate" ]]; then
          echo "| $seq | $seed | $path | ${first:-never} | ${poses:-0} | | $fr | X (no evaluable output: vins.log, eval.log) | X | | $est | $wall | $cpu | $ratio |"
          continue
        fi
        local pct mark
        pct=$(awk -v a="$ate" -v p="$path" 'BEGIN { printf "%.3f", (p > 0 ? 100 * a / p : 0) }')
        mark=$(awk -v q="$pct" 'BEGIN { print (q > 10 ? "X " : "") }')
        printf "| %s | %s | %s | %s | %s | %s | %s | %s%.4f | %s%s | %s | %s | %s | %s | %s |\n" "$seq" "$seed" \
          "$path" "$first" "$poses" "$cov" "$fr" "$mark" "$ate" "$mark" "$pct" "$scale" "$est" "$wall" "$cpu" "$ratio"
      done
    done
  } >"$md"
  # Median over seeds per sequence; X runs count as infinite (as in scripts/run_suite.sh).
  {
    echo
    echo "| sequence | runs | median ATE (m) | median % of path | X | ATE per seed (m) |"
    echo "|---|---|---|---|---|---|"
    for seq in $only; do
      local rows n x mid
      rows=$(grep "^| $seq |" "$md" || true)
      [[ -z "$rows" ]] && continue
      n=$(echo "$rows" | wc -l)
      x=$(echo "$rows" | awk -F'|' '$9 ~ /X/' | wc -l)
      mid=$(( (n + 1) / 2 ))
      med() { echo "$rows" | awk -F'|' -v c="$1" '{ v = $c; if (v ~ /X/) v = 1e9; print v + 0 }' |
              sort -g | sed -n "${mid}p" | awk -v f="$2" '{ if ($1 >= 1e9) print "X"; else printf f, $1 }'; }
      local per
      per=$(echo "$rows" | awk -F'|' '{ v = $9; gsub(/^ +| +$/, "", v); if (v ~ /^X/) v = (v ~ /no output/ ? "X (none)" : v);
                                        printf "%s%s: %s", (NR > 1 ? ", " : ""), $3 + 0, v }')
      echo "| $seq | $n | $(med 9 %.4f) | $(med 10 %.3f) | $x | $per |"
    done
  } >>"$md"
  cat "$md"
}

# ---------------------------------------------------------------------------------------------
suite() {
  local out="$1"
  shift
  local seeds="1 2 3 4 5" only="$suite_all" work="" keep=0 retry=0 cfg=()
  while [[ $# -gt 0 ]]; do
    case "$1" in
      --seeds) seeds="$2"; shift 2 ;;
      --only) only="$2"; shift 2 ;;
      --work) work="$2"; shift 2 ;;
      --keep) keep=1; shift ;;
      --retry-failed) retry=1; shift ;;
      --noise | --g-norm | --max-solver-time) cfg+=("$1" "$2"); shift 2 ;;
      *) die "suite: unknown option $1" ;;
    esac
  done
  local sim="$build/datasets/simulator/mdevio_simulate"
  [[ -x "$sim" ]] || die "missing $sim (build the project first)"
  [[ -x "$build/evaluation/mdevio_eval" ]] || die "missing $build/evaluation/mdevio_eval"
  vins_bin >/dev/null
  mkdir -p "$out"
  out="$(cd "$out" && pwd)"
  work="${work:-$out/_sequences}"
  for seed in $seeds; do
    for seq in $only; do
      local dir="$out/${seq}_s${seed}" sdir="$work/${seq}_s${seed}"
      if [[ -f "$dir/eval.json" || ( $retry -eq 0 && -f "$dir/done" ) ]]; then
        echo "skip: $seq seed $seed (done)"
        continue
      fi
      local extra=()
      if [[ "$seq" == euroc_mav ]]; then
        [[ -d "$shared_data/trajectories/euroc" ]] ||
          { echo "skip: euroc_mav needs $shared_data/trajectories/euroc" >&2; continue; }
        extra=(--shared-data "$shared_data")
      fi
      mkdir -p "$dir" "$work"
      rm -rf "$sdir" "$dir/done"
      local t0 rc=0
      t0=$(date +%s)
      "${nice_cmd[@]}" "$sim" --sequence "$seq" --seed "$seed" --out "$sdir" --threads 1 \
        --no-depth --no-networks ${extra[@]+"${extra[@]}"} >"$dir/simulate.log" 2>&1 || rc=$?
      if [[ $rc -ne 0 ]]; then
        echo "simulate failed: $seq seed $seed (see $dir/simulate.log)" >&2
        rm -rf "$sdir"
        continue
      fi
      local t1
      t1=$(date +%s)
      run_one "$sdir" "$dir" ${cfg[@]+"${cfg[@]}"}
      [[ $keep -eq 1 ]] || rm -rf "$sdir"
      touch "$dir/done"
      local ate="X"
      [[ -f "$dir/eval.json" ]] &&
        ate=$(grep -o '"ate_translation_m": {"count": [0-9]*, "rmse": [0-9.e+-]*' "$dir/eval.json" | sed 's/.*"rmse": //')
      echo "done: $seq seed $seed: ATE $ate m (render $((t1 - t0)) s, VINS $(cut -d' ' -f1 "$dir/time.txt") s wall)"
    done
  done
  write_table "$out" "$seeds" "$only" >/dev/null
  echo "table: $out/vins_mono.md"
}

# ---------------------------------------------------------------------------------------------
main() {
  [[ $# -ge 1 ]] || usage
  cmd="$1"
  shift
  case "$cmd" in
    config)
      [[ $# -ge 2 ]] || usage
      write_config "$@" ;;
    run)
      [[ $# -ge 2 ]] || usage
      [[ -x "$build/evaluation/mdevio_eval" ]] || die "missing $build/evaluation/mdevio_eval"
      run_one "$@"
      cat "$2/eval.log" 2>/dev/null || echo "no estimate: see $2/vins.log" ;;
    suite)
      [[ $# -ge 1 && "$1" != -* ]] || usage
      suite "$@" ;;
    table)
      [[ $# -ge 1 ]] || usage
      out="$1"; shift
      seeds="1 2 3 4 5"; only="$suite_all"
      while [[ $# -gt 0 ]]; do
        case "$1" in
          --seeds) seeds="$2"; shift 2 ;;
          --only) only="$2"; shift 2 ;;
          *) die "table: unknown option $1" ;;
        esac
      done
      write_table "$out" "$seeds" "$only" ;;
    -h | --help | help) usage ;;
    *) die "unknown command $cmd (config, run, suite, table)" ;;
  esac
}

# One line: bash has read all of it before the suite starts, so editing this file meanwhile is safe.
main "$@"; exit $?
