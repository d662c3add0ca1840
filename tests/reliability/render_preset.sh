#!/usr/bin/env bash
# Test fixture: renders a simulator preset once as a EuRoC folder (with both simulated
# networks' maps, without ground-truth depth) for the runs that share it.
#   render_preset.sh MDEVIO_SIMULATE OUT_DIR PRESET SEED DURATION_S
set -euo pipefail
[[ $# -eq 5 ]] || { sed -n '2,4p' "$0" >&2; exit 2; }
sim="$1" out="$2" preset="$3" seed="$4" duration="$5"
rm -rf "$out"
mkdir -p "$(dirname "$out")"
if ! "$sim" --sequence "$preset" --seed "$seed" --duration "$duration" --no-depth \
     --out "$out" >"$out.log" 2>&1; then
  cat "$out.log"
  echo "render_preset: rendering $preset (seed $seed, $duration s) into $out failed" >&2
  exit 1
fi
echo "render_preset: $preset seed $seed, $duration s -> $out"
