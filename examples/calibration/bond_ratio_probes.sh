#!/usr/bin/env bash
# Which model change moves the bending strength against the blade force?
#
# The calibration needs sigma_c / F_max = 6.75 MPa / 8.62 N = 0.783 MPa/N (paper Table 1 and its shear tests).
# Strength multipliers scale both tests alike, so only a change that moves this ratio can let both targets be
# met. This runs one bending and one shear test per candidate (packing seed 1, one thread each, two at a time)
# and prints the ratio of each. Finished runs are kept (their summary.json) and not redone.
#   bash examples/calibration/bond_ratio_probes.sh [OUT]          (about 45 min on 2 cores, of which the 0.15 mm
#   particles' shear run takes 28 min alone)
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$here/build/stalklab"
out="${1:-$here/out/bond_ratio}"
mkdir -p "$out"

# name | options (added to the default stalk file's set: k_n 3.283e11, k_t 9.058e10 N/m^3, sigma_max 1.6e7,
# tau_max 2e6 Pa, R_B 0.18 mm, random packing r = 0.2 mm)
probes=(
  "committed_set|"
  "kt_over_kn_0.08|--kn 5e11 --kt 4e10"
  "kt_over_kn_0.05|--kn 8e11 --kt 4e10"
  "kt_over_kn_0.0125|--kn 8e11 --kt 1e10"
  "rind_strong_pith_weak|--sigma-max 8e6 --tau-max 1e6 --rind-strength-factor 3"
  "axial_fibres_30deg|--axial-bond-angle-deg 30 --axial-stiffness-factor 4 --axial-strength-factor 4"
  "blade_0.1mm|SHEAR_ONLY --blade-thickness-mm 0.1"
  "particles_0.15mm|--particle-radius-mm 0.15 --bond-radius-mm 0.135"
  "tau_over_sigma_2|--tau-max 3.2e7"
)

# The study's bending figures are at 0.4 m/s, the bending protocol's speed when they were run (it is now 0.1 m/s;
# docs/calibration/bond_ratio_study.md, "The bending test's loading rate").
rate() { [ "$1" = bend ] && echo "--speed-mm-per-s 400" || true; }
jobs_running() { jobs -rp | wc -l; }
run() {  # test name options...
  local test="$1" name="$2"; shift 2
  local dir="$out/${name}_$test"
  [ -f "$dir/summary.json" ] && return 0
  while [ "$(jobs_running)" -ge 2 ]; do sleep 2; done
  echo "running $test $name $*"
  ("$bin" "$test" --threads 1 --seed 1 $(rate "$test") --out "$dir" "$@" > "$dir.log" 2>&1 || echo "FAILED: $dir.log") &
}
for p in "${probes[@]}"; do
  name="${p%%|*}"; opts="${p#*|}"
  if [[ "$opts" == SHEAR_ONLY* ]]; then
    run shear "$name" ${opts#SHEAR_ONLY}
  else
    run bend "$name" $opts
    run shear "$name" $opts
  fi
done
wait

python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
def get(path, key):
    try:
        return json.load(open(path))[key]
    except (OSError, KeyError, ValueError):
        return None
base_bend = get(os.path.join(out, "committed_set_bend", "summary.json"), "sigma_c_Pa")
print("| candidate | sigma_c [MPa] | F_max [N] | sigma_c / F_max [MPa/N] (needed 0.783) |")
print("|---|---:|---:|---:|")
names = sorted({d.rsplit("_", 1)[0] for d in os.listdir(out) if os.path.isdir(os.path.join(out, d))})
for n in names:
    s = get(os.path.join(out, n + "_bend", "summary.json"), "sigma_c_Pa")
    note = ""
    if s is None and base_bend is not None:  # shear-only candidates: the bending test does not see the blade
        s, note = base_bend, " (bending of the committed set)"
    f = get(os.path.join(out, n + "_shear", "summary.json"), "F_max_N")
    ratio = f"{s * 1e-6 / f:.3f}" if s and f else "-"
    print(f"| {n}{note} | {s * 1e-6 if s else float('nan'):.3f} | {f if f else float('nan'):.2f} | {ratio} |")
PY
echo "runs: $out"
