#!/usr/bin/env bash
# End-to-end smoke test of the virtual lab's commands (a separate test from cli_smoke.sh, so that the two run side by
# side): validate over two packings and its rerun, calibrate --verify-only on validate's runs, validate
# --bending-zero-speed reusing the full-speed runs, calibrate elasticity, and conflicting calibrate options refused.
set -euo pipefail
tool=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# validate: the three tests (bending, shear, tensile) on a coarse stalk over two packings, one JSON object with the
# issue's keys, the verdict and the strength-scaling bound; a rerun reuses the six runs. The coarse runs come near
# or above the quasi-static bound (kinetic/work up to the peak 0.05), so they are accepted as such.
printf '[stalk]\nlength_mm = 34\nparticle_radius_mm = 0.6\npacking = "random"\n[bond]\nradius_mm = 0.5\n' > "$out/coarse.toml"
"$tool" validate --stalk "$out/coarse.toml" --seeds 2 -j 2 --accept-non-quasi-static --out "$out/val" --json > "$out/val.json" 2> "$out/val.err" ||
  { cat "$out/val.err"; exit 1; }
for key in sigma_c_Pa sigma_c_sd_Pa F_shear_max_N F_shear_max_sd_N E_Pa E_sd_Pa nu verified verification target_in_ci \
           strength_scaling_bound best_relative_error reachable; do
  grep -q "\"$key\": " "$out/val.json" || { echo "validate: no $key"; cat "$out/val.json"; exit 1; }
done
grep -q '"sigma_c_sd_Pa": null' "$out/val.json" && { echo "validate: two packings gave no SD"; exit 1; }
cmp -s "$out/val.json" "$out/val/validate.json" || { echo "validate: stdout and validate.json differ"; exit 1; }
"$tool" validate --stalk "$out/coarse.toml" --seeds 2 -j 2 --accept-non-quasi-static --out "$out/val" --json > "$out/val2.json" 2> "$out/val2.err"
if grep -q "done in" "$out/val2.err"; then echo "validate: the rerun ran again"; cat "$out/val2.err"; exit 1; fi
[ "$(ls -d "$out"/val/runs/*/ | wc -l)" = 6 ] || { ls "$out/val/runs"; exit 1; }
cmp -s "$out/val.json" "$out/val2.json" || { echo "validate: the rerun changed the result"; exit 1; }
# calibrate --verify-only verifies that file's bond set as it is: it reuses validate's four runs (no design, no
# search, nothing run again) and reports the same means; it writes the file only with --write (validate's two
# tensile runs stay beside the four)
"$tool" calibrate all --verify-only --stalk "$out/coarse.toml" --verify-seeds 2 -j 2 --no-rate-check --accept-non-quasi-static \
  --write "$out/cal_written.toml" --out "$out/val" > "$out/cal.log" 2>&1 && rc=0 || rc=$?
[ "$rc" = 3 ] || { echo "calibrate --verify-only: exit $rc (a coarse stalk fails the verification: 3)"; cat "$out/cal.log"; exit 1; }
if grep -q "done in" "$out/cal.log"; then echo "calibrate --verify-only ran again"; cat "$out/cal.log"; exit 1; fi
[ "$(ls -d "$out"/val/runs/*/ | wc -l)" = 6 ] || { ls "$out/val/runs"; exit 1; }
grep -q "Skipped (--verify-only)" "$out/val/report.md" || { cat "$out/val/report.md"; exit 1; }
[ ! -e "$out/cal_written.toml" ] || { echo "calibrate --verify-only wrote a failed set"; exit 1; }
python3 - "$out/val.json" "$out/val/calibration.json" <<'PY'
import json, sys
v, c = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))["feedback_on"]
for key, test in (("sigma_c_Pa", "bending"), ("F_shear_max_N", "shear")):
    m = c["verification_" + test]["mean"]
    assert abs(m - v[key]) <= 1e-9 * abs(v[key]), (key, m, v[key])
assert "direct" not in c and "bending_design" not in c and "shear_design" not in c, sorted(c)
PY
# validate --bending-zero-speed: seed 1's bending is 2 sigma_c(v/2) - sigma_c(v); the full-speed runs are reused
# and only the half-speed bending run is new
"$tool" validate --stalk "$out/coarse.toml" --seeds 1 -j 2 --bending-zero-speed --accept-non-quasi-static --out "$out/val" --json \
  > "$out/valz.json" 2> "$out/valz.err" || { cat "$out/valz.err"; exit 1; }
[ "$(ls -d "$out"/val/runs/*/ | wc -l)" = 7 ] || { ls "$out/val/runs"; exit 1; }
python3 - "$out/valz.json" "$out/val/runs" <<'PY'
import glob, json, os, sys
v = json.load(open(sys.argv[1]))
assert v["bending_zero_speed"] is True, v
runs = {}
for f in glob.glob(os.path.join(sys.argv[2], "bend_s1_*", "summary.json")):
    s = json.load(open(f))
    runs[s["probe_speed_m_per_s"]] = s["sigma_c_Pa"]
assert len(runs) == 2 and abs(max(runs) - 2 * min(runs)) < 1e-12, runs
limit = 2 * runs[min(runs)] - runs[max(runs)]
assert abs(v["sigma_c_Pa"] - limit) <= 1e-9 * abs(limit), (v["sigma_c_Pa"], runs)
PY
# calibrate elasticity: the stiffness pair scaled together to the tensile modulus on packings 4000 to 4003 (k_t/k_n
# and the strengths kept), then the tensile test verified on packings 1 to 4; no bending or shear run. The coarse
# stalk's packings scatter by tens of per cent, so its verification may fail (exit 3); the stage itself converges.
"$tool" calibrate elasticity --stalk "$out/coarse.toml" --elasticity-seeds 4 --verify-seeds 2 -j 2 --no-rate-check --no-write \
  --accept-non-quasi-static --out "$out/cale" > "$out/cale.log" 2>&1 && rc=0 || rc=$?
[ "$rc" = 0 ] || [ "$rc" = 3 ] || { echo "calibrate elasticity: exit $rc"; cat "$out/cale.log"; exit 1; }
python3 - "$out/cale/calibration.json" "$out/cale/runs" <<'PY'
import glob, json, os, sys
c = json.load(open(sys.argv[1]))["feedback_on"]
assert sorted(k for k in c if k not in ("bond", "passed")) == ["elasticity_stage", "verification_tensile"], sorted(c)
st = c["elasticity_stage"]
assert st["converged"] and abs(st["evaluations"][st["best"]]["relative_error"]) <= 0.025, st
s0, b = st["start"], c["bond"]
m = b["kn_N_per_m3"] / s0["kn_N_per_m3"]
assert abs(b["kt_N_per_m3"] / s0["kt_N_per_m3"] - m) < 1e-9 * m and abs(m - st["multiplier"]) < 1e-9 * m, (m, st)
assert b["sigma_max_Pa"] == s0["sigma_max_Pa"] and b["R_B_m"] == s0["R_B_m"], (b, s0)
runs = [os.path.basename(p) for p in glob.glob(os.path.join(sys.argv[2], "*"))]
assert runs and all(r.startswith("tensile_s") for r in runs), runs
PY
grep -q "### Elasticity" "$out/cale/report.md" || { cat "$out/cale/report.md"; exit 1; }
if "$tool" calibrate all --verify-only --direct-only --out "$out/calbad" > "$out/calbad.log" 2>&1; then
  echo "--verify-only with --direct-only accepted"; exit 1; fi
grep -q -- "--verify-only and --direct-only exclude each other" "$out/calbad.log" || { cat "$out/calbad.log"; exit 1; }
echo "cli smoke (lab): ok"
