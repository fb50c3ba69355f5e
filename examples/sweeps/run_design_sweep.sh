#!/usr/bin/env bash
# Runs a design sweep and summarises it: the best design per metric and the main effects of each grid parameter.
#   bash examples/sweeps/run_design_sweep.sh [SWEEP.toml] [JOBS]
# Interrupt it at any time (Ctrl-C) and start it again: finished runs are kept and not redone.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
file="${1:-$here/examples/sweeps/shear_wedge_speed.toml}"
jobs="${2:-2}"
name="$(basename "$file" .toml)"
out="$here/out/sweeps/$name"
"$here/build/stalklab" sweep "$file" -j "$jobs" --out "$out" || echo "some runs failed: see the status and error columns of $out/results.csv"
echo
cat "$out/summary.md"
echo
echo "rows: $out/results.csv  (one per run: inputs, seed, metrics, status, version, wall time)"
