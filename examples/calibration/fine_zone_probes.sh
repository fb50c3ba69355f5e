#!/usr/bin/env bash
# Can a fine zone stand in for a finer packing of the whole stalk?
#
# The blade force falls with the particle size (F_max ~ r^0.64) and the bending strength does not (sigma_c ~ r^0.04;
# examples/calibration/resolution_probes.sh), so the ratio the calibration needs, 0.783 MPa/N, is reached near
# r = 0.08 mm: 16x the particles of the default stalk. A fine zone (StalkSpec::fine_radius, `[fine_zone]` in the
# stalk file) packs only a slab at mid-length finely, where the probe and the blade load the stalk; its bonds keep
# the modulus (R_B x lambda, k_n and k_t / lambda).
#
# This runs the committed set (calibration/stalk.toml) with a fine zone: sharp and graded, 0.12 and 0.1 mm, 4 and
# 8 mm wide, and a zone of r = 0.1999 mm (the zone's packing path with lambda ~ 1), and prints sigma_c, F_max, their ratio and where the bending breaks lie, beside the uniform packings of
# the resolution series (out/resolution, when present). Finished runs (their summary.json) are kept.
#   bash examples/calibration/fine_zone_probes.sh [OUT]     (about 4 h on 2 cores)
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$here/build/stalklab"
out="${1:-$here/out/fine_zone}"
mkdir -p "$out"

# The study's bending figures are at 0.4 m/s, the bending protocol's speed when they were run (it is now 0.1 m/s;
# docs/calibration/bond_ratio_study.md, "The bending test's loading rate").
rate() { [ "$1" = bend ] && echo "--speed-mm-per-s 400" || true; }
jobs_running() { jobs -rp | wc -l; }
run() {  # test r_fine width transition seed
  local test="$1" r="$2" w="$3" t="$4" seed="$5"
  local name="f${r}_w${w}_s${seed}_$test"
  [ "$t" != 0 ] && name="f${r}_w${w}_t${t}_s${seed}_$test"
  local dir="$out/$name"
  [ -f "$dir/summary.json" ] && return 0
  while [ "$(jobs_running)" -ge 2 ]; do sleep 2; done
  echo "running $name"
  ("$bin" "$test" --threads 1 --seed "$seed" $(rate "$test") --fine-radius-mm "$r" --fine-width-mm "$w" \
      --fine-transition-mm "$t" --out "$dir" > "$dir.log" 2>&1 || echo "FAILED: $dir.log") &
}
run shear 0.12 4 1.5 1; run bend 0.12 4 1.5 1                           # graded zones
run bend 0.12 4 1.5 2
run bend 0.12 8 1.5 1
run bend 0.1 4 1.5 1
for seed in 1 2; do run bend 0.1999 4 1.5 "$seed"; done                  # the zone's packing path at lambda ~ 1
for r in 0.12 0.1; do run shear "$r" 4 0 1; run bend "$r" 4 0 1; done   # sharp zones
run shear 0.1 4 1.5 1; run shear 0.08 4 1.5 1                            # finer graded zones, several packings
run bend 0.1 4 1.5 2
for seed in 1 2 3; do run bend 0.08 4 1.5 "$seed"; done
wait

python3 - "$out" "$here/out/resolution" <<'PY'
import csv, glob, json, os, statistics, sys
out, uniform = sys.argv[1], sys.argv[2]

def breaks(d, centre):  # median |x - centre| of the bending breaks [mm]
    xs = [abs(float(r["x_m"]) - centre) * 1e3 for r in csv.DictReader(open(os.path.join(d, "breaks.csv")))]
    return statistics.median(xs) if xs else float("nan")

rows = {}
for path in sorted(glob.glob(os.path.join(out, "f*_s*_*", "summary.json"))):
    name = os.path.basename(os.path.dirname(path))
    config, test = name.rsplit("_", 1)
    s = json.load(open(path))
    e = rows.setdefault(config, {"particles": s["particles"]})
    if test == "bend":
        e["bend"] = s["sigma_c_Pa"] * 1e-6
        e["where"] = breaks(os.path.dirname(path), 0.5 * s["stalk"]["length_m"])
    else:
        e["shear"] = s["F_max_N"]
for path in sorted(glob.glob(os.path.join(uniform, "r0.1*_s1_*", "summary.json"))):
    name = os.path.basename(os.path.dirname(path))
    config, test = name.rsplit("_", 1)
    s = json.load(open(path))
    e = rows.setdefault("uniform " + config, {"particles": s["particles"]})
    if test == "bend":
        e["bend"] = s["sigma_c_Pa"] * 1e-6
        e["where"] = breaks(os.path.dirname(path), 0.5 * s["stalk"]["length_m"])
    else:
        e["shear"] = s["F_max_N"]

print("| run: f(fine radius [mm])_w(width [mm])_t(transition [mm], none: sharp)_s(seed) | particles | sigma_c [MPa] | F_max [N] | "
      "ratio [MPa/N] (needed 0.783) | bending breaks: median distance from the probe [mm] |")
print("|---|---:|---:|---:|---:|---:|")
for config, e in rows.items():
    b, f = e.get("bend"), e.get("shear")
    cell = lambda v, fmt: format(v, fmt) if v is not None else "-"
    q = b / f if b is not None and f is not None else None
    print(f"| {config} | {e['particles']} | {cell(b, '.3f')} | {cell(f, '.2f')} | {cell(q, '.3f')} | "
          f"{cell(e.get('where'), '.2f')} |")

# Graded 4 mm zones over their packings: the ratio of the means, and the smallest error that one common strength
# factor leaves on both targets, e = |q - q*| / (q + q*) (lab::strength_scaling_bound).
q_star = 6.75 / 8.62
groups = {}
for config, e in rows.items():
    if config.startswith("uniform") or "_t1.5_" not in config or "_w4_" not in config:
        continue
    g = groups.setdefault(config.split("_")[0][1:], {"bend": [], "shear": []})
    for k in ("bend", "shear"):
        if k in e:
            g[k].append(e[k])
print()
print("| fine radius [mm] | bending packings | sigma_c [MPa] mean +- SD | shear packings | F_max [N] mean +- SD | "
      "ratio of means [MPa/N] (window 0.745-0.823) | e after strength scaling |")
print("|---:|---:|---:|---:|---:|---:|---:|")
def ms(v):
    if not v:
        return "-"
    return f"{statistics.mean(v):.3f} +- {statistics.stdev(v):.3f}" if len(v) > 1 else f"{v[0]:.3f}"
for r in sorted(groups, key=float, reverse=True):
    g = groups[r]
    q = statistics.mean(g["bend"]) / statistics.mean(g["shear"]) if g["bend"] and g["shear"] else None
    e = abs(q - q_star) / (q + q_star) if q is not None else None
    print(f"| {r} | {len(g['bend'])} | {ms(g['bend'])} | {len(g['shear'])} | {ms(g['shear'])} | "
          f"{format(q, '.3f') if q is not None else '-'} | {format(100 * e, '.1f') + ' %' if e is not None else '-'} |")
PY
echo "runs: $out"
