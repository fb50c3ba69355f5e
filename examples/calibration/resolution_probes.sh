#!/usr/bin/env bash
# How does the bending-to-blade ratio depend on the particle size?
#
# The calibration needs sigma_c / F_max = 6.75 MPa / 8.62 N = 0.783 MPa/N; the committed bond set gives about 0.4
# at r = 0.2 mm (docs/calibration/bond_ratio_study.md). A bonded-particle model's strength does not depend on the
# particle size when the bond stresses are fixed, but its fracture toughness grows like sqrt(r): the crack tip can
# be no sharper than a particle. Bending is strength-limited and a razor cut is toughness-limited, so the ratio
# should grow like r^-1/2 as the packing gets finer.
#
# This runs the bending and the shear test of the committed set at r = 0.3, 0.25, 0.2 and 0.15 mm (packing seeds
# 1-3) with the macroscopic elasticity held fixed: k_n and k_t scale with 0.2 mm / r (the
# modulus of a bonded packing goes like k_n r), R_B stays 0.9 r, sigma_max and tau_max are unchanged. It fits
# ratio = c r^p and prints the radius at which the fit reaches 0.783; one packing at r = 0.12 mm, left out of the
# fit, checks its prediction. Finished runs (their summary.json) are kept.
#   bash examples/calibration/resolution_probes.sh [OUT]     (about 2 h on 2 cores; the 0.15 mm runs, 18940
#                                                            particles, take 50 min of it, the 0.12 mm check 50 min)
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$here/build/stalklab"
out="${1:-$here/out/resolution}"
mkdir -p "$out"

kn=3.283132236e11 kt=9.05793592e10  # the default stalk file's set (calibration/stalk.toml) at r = 0.2 mm
# The study's bending figures are at 0.4 m/s, the bending protocol's speed when they were run (it is now 0.1 m/s;
# docs/calibration/bond_ratio_study.md, "The bending test's loading rate").
rate() { [ "$1" = bend ] && echo "--speed-mm-per-s 400" || true; }
jobs_running() { jobs -rp | wc -l; }
run() {  # test r seed
  local test="$1" r="$2" seed="$3"
  local dir="$out/r${r}_s${seed}_$test"
  [ -f "$dir/summary.json" ] && return 0
  while [ "$(jobs_running)" -ge 2 ]; do sleep 2; done
  local s; s="$(python3 -c "print(0.2 / $r)")"
  local args=(--particle-radius-mm "$r" --bond-radius-mm "$(python3 -c "print(round(0.9 * $r, 6))")"
              --kn "$(python3 -c "print($kn * $s)")" --kt "$(python3 -c "print($kt * $s)")")
  echo "running $test r=$r mm seed $seed ${args[*]}"
  ("$bin" "$test" --threads 1 --seed "$seed" $(rate "$test") --out "$dir" "${args[@]}" > "$dir.log" 2>&1 || echo "FAILED: $dir.log") &
}
# the slow ones first, so that the small ones fill the other core
for seed in 1 2 3; do run shear 0.15 "$seed"; done
for r in 0.3 0.25 0.2; do
  for seed in 1 2 3; do run bend "$r" "$seed"; run shear "$r" "$seed"; done
done
for seed in 1 2 3; do run bend 0.15 "$seed"; done
# a finer size that the fit does not see (one packing): its prediction is checked below (about 50 min more)
run shear 0.12 1
run bend 0.12 1
wait

python3 - "$out" <<'PY'
import glob, json, math, os, statistics, sys
out = sys.argv[1]
rows, parts = {}, {}
for path in glob.glob(os.path.join(out, "r*_s*_*", "summary.json")):
    r, seed, test = os.path.basename(os.path.dirname(path))[1:].split("_")
    s = json.load(open(path))
    rows.setdefault(float(r), {}).setdefault(test, []).append(s["sigma_c_Pa"] * 1e-6 if test == "bend" else s["F_max_N"])
    parts[float(r)] = s["particles"]

def log_mean(v):  # log of the mean and its standard error (delta method); None without scatter
    m = statistics.mean(v)
    se = statistics.stdev(v) / m / math.sqrt(len(v)) if len(v) > 1 else None
    return math.log(m), se

def fit(points):  # weighted least squares y = a + p x, weights 1/se^2: p and its standard error
    w = [1 / se ** 2 for _, _, se in points]
    W = sum(w)
    mx = sum(wi * x for wi, (x, _, _) in zip(w, points)) / W
    my = sum(wi * y for wi, (_, y, _) in zip(w, points)) / W
    sxx = sum(wi * (x - mx) ** 2 for wi, (x, _, _) in zip(w, points))
    p = sum(wi * (x - mx) * (y - my) for wi, (x, y, _) in zip(w, points)) / sxx
    return my - p * mx, p, math.sqrt(1 / sxx)

print("| r [mm] | particles | packings | sigma_c [MPa] | F_max [N] | ratio [MPa/N] (needed 0.783) |")
print("|---:|---:|---:|---:|---:|---:|")
pb, pf, pq, single = [], [], [], []
for r in sorted(rows):
    b, f = rows[r].get("bend", []), rows[r].get("shear", [])
    if not b or not f:
        continue
    sd = lambda v, fmt: format(statistics.stdev(v), fmt) if len(v) > 1 else "-"  # no scatter from one packing
    q = statistics.mean(b) / statistics.mean(f)
    print(f"| {r:g} | {parts[r]} | {min(len(b), len(f))} | {statistics.mean(b):.3f} +- {sd(b, '.3f')} | "
          f"{statistics.mean(f):.2f} +- {sd(f, '.2f')} | {q:.3f} |")
    (yb, sb), (yf, sf) = log_mean(b), log_mean(f)
    if not (sb and sf):
        single.append((r, statistics.mean(b), statistics.mean(f)))
    else:
        x = math.log(r)
        pb.append((x, yb, sb))
        pf.append((x, yf, sf))
        pq.append((x, yb - yf, math.hypot(sb, sf)))
if len(pq) >= 3:
    print("\npower laws in r (weighted by the packing scatter; +- one standard error of the exponent):")
    for name, pts in (("sigma_c", pb), ("F_max", pf), ("ratio", pq)):
        a, p, se = fit(pts)
        print(f"  {name:8s} ~ r^({p:+.2f} +- {se:.2f})")
    print("  (a bonded packing's strength does not depend on r; its toughness grows like r^0.5)")
    (ab, p_b, _), (af, p_f, _) = fit(pb), fit(pf)
    for r, bm, fm in single:  # sizes with one packing are not fitted: the fit predicts them
        eb, ef = math.exp(ab + p_b * math.log(r)), math.exp(af + p_f * math.log(r))
        print(f"  r = {r:g} mm (one packing, not fitted): sigma_c {bm:.3f} MPa, predicted {eb:.3f} ({bm / eb - 1:+.1%}); "
              f"F_max {fm:.2f} N, predicted {ef:.2f} ({fm / ef - 1:+.1%}); ratio {bm / fm:.3f}, predicted {eb / ef:.3f}")
    a, p, se = fit(pq)
    if p < 0:
        for goal, what in ((0.745, "the lower edge of the window where both tolerances are in reach"),
                           (0.783, "the targets' ratio")):
            r_need = math.exp((math.log(goal) - a) / p)
            print(f"  the ratio reaches {goal} MPa/N ({what}) at r = {r_need:.3f} mm: "
                  f"{(0.2 / r_need) ** 3:.0f}x the particles of r = 0.2 mm")
PY
echo "runs: $out"
