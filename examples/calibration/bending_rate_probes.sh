#!/usr/bin/env bash
# Where does the bending test's rate effect come from? A failing stalk bends stronger the faster the probe goes
# (committed set, r 0.2 mm: 3.713 / 3.561 / 3.488 MPa at 0.2 / 0.1 / 0.05 m/s). Viscous contact dashpots would
# give a time constant near 1e-7 s, 1e4 too short to matter at these speeds; the stalk's first bending period is
# about 1 ms, which points to inertia (the load keeps rising during the finite unloading) and to F_max read from
# raw samples. This separates the candidates on a coarse stalk (r 0.35 mm, about 9x cheaper than the default):
#   default     restitution 0.5 stalk-stalk, 0.365 stalk-steel; Cundall local damping 0.3 (the protocol)
#   elastic     restitution 1 at every contact (no dashpots), local damping 0.3
#   ld0.05      local damping 0.05 (nearly none)
#   ld0.15      local damping 0.15
#   ld0.6       local damping 0.6
# each at 0.2, 0.1, 0.05 and 0.025 m/s, printing the raw peak and the filtered one (lab/loading.h filtered_peak: the
# reaction averaged over each sample interval, then a 0.1 mm moving average) side by side.
# Finished runs (their summary.json) are kept; rerun to resume.
#   bash examples/calibration/bending_rate_probes.sh [OUT] [SEED]     (about 15 min on one core)
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
bin="${BIN:-$here/build/stalklab}"
out="${1:-$here/out/bending_rate}"
seed="${2:-1}"
mkdir -p "$out"
stalk=(--particle-radius-mm 0.35 --bond-radius-mm 0.315 --packing random --seed "$seed")
run() {  # name speed_mm_per_s flags...
  local name="$1" v="$2"; shift 2
  local dir="$out/${name}_v${v}_s${seed}"
  [ -f "$dir/summary.json" ] && return 0
  "$bin" bend --threads 1 --out "$dir" --speed-mm-per-s "$v" "${stalk[@]}" "$@" > "$dir.log" 2>&1 ||
    { echo "failed: $dir (see $dir.log)"; return 1; }
}
for v in 200 100 50 25; do
  run default "$v"
  run elastic "$v" --elastic-contacts
  run ld0.05 "$v" --local-damping 0.05
  run ld0.15 "$v" --local-damping 0.15
  run ld0.6 "$v" --local-damping 0.6
done
/usr/bin/python3 - "$out" "$seed" <<'PY'
import json, os, sys
out, seed = sys.argv[1], sys.argv[2]
print("| case | speed [m/s] | sigma_c raw [MPa] | sigma_c filtered [MPa] | filtered / raw | kinetic/work max | steps | wall [s] |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for case in ("default", "elastic", "ld0.05", "ld0.15", "ld0.6"):
    rows = []
    for v in (200, 100, 50, 25):
        f = os.path.join(out, f"{case}_v{v}_s{seed}", "summary.json")
        if not os.path.exists(f):
            continue
        j = json.load(open(f))
        raw = j.get("sigma_c_raw_Pa", j["sigma_c_Pa"]) * 1e-6  # builds before the filtered headline: sigma_c was raw
        filt = j["sigma_c_filtered_Pa"] * 1e-6
        rows.append((v, raw, filt))
        print(f"| {case} | {v / 1000:.3f} | {raw:.3f} | {filt:.3f} | {filt / raw:.3f} | "
              f"{j['kinetic_to_work_max']:.4f} | {j['steps']} | {j['wall_s']:.0f} |")
    if len(rows) >= 3:
        (_, r1, f1), (_, r05, f05) = rows[1], rows[2]
        print(f"| {case}: linear zero-speed limit from 0.1 and 0.05 m/s | | {2 * r05 - r1:.3f} | {2 * f05 - f1:.3f} | | | | |")
PY
