#!/usr/bin/env bash
# End-to-end smoke test of the command-line tool: short bending and shear runs write their files (frames and
# ParaView series included), saved snapshots re-render, the rig meshes and tool files load; bad input is refused
# with a message naming the option, file or key.
set -euo pipefail
tool=$1
repo=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Help texts go to a file before grep -q reads them: grep exits at its first match, and under pipefail the tool
# would fail on SIGPIPE writing the rest.
"$tool" --help > "$out/help"; grep -q bend "$out/help"
"$tool" bend --help > "$out/help"; grep -q -- --check-rate "$out/help"
"$tool" bend --length-mm 14 --span-mm 10 --stroke-mm 0.2 --speed-mm-per-s 500 --out "$out/bend" > "$out/log" 2>&1
for f in curve.csv breaks.csv summary.json; do
  [ -s "$out/bend/$f" ] || { echo "missing $f"; cat "$out/log"; exit 1; }
done
head -1 "$out/bend/curve.csv" | grep -q '^deflection_m,force_N'
grep -q '"F_max_N"' "$out/bend/summary.json"
grep -q 'sigma_c' "$out/log"
grep -q "wrote $out/bend" "$out/log"
# --check-rate: the half-speed run and the linear zero-speed limit 2 F(v/2) - F(v) in the summary
"$tool" bend --length-mm 14 --span-mm 10 --stroke-mm 0.1 --speed-mm-per-s 500 --particle-radius-mm 0.35 --check-rate \
  --out "$out/bendrate" > "$out/rlog" 2>&1 || { cat "$out/rlog"; exit 1; }
grep -q 'zero-speed limit' "$out/rlog" || { echo "bend --check-rate: no zero-speed limit"; cat "$out/rlog"; exit 1; }
python3 - "$out/bendrate/summary.json" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
r = s["rate_check"]
assert abs(r["probe_speed_m_per_s"] - 0.25) < 1e-12, r
f0 = 2 * r["F_max_N"] - s["F_max_N"]
assert abs(r["F_max_linear_zero_speed_N"] - f0) <= 1e-9 * abs(f0), (r, s["F_max_N"])
PY
if "$tool" bend --packing hexagonal > "$out/bad" 2>&1; then echo "bad packing accepted"; exit 1; fi
grep -q -- '--packing' "$out/bad"
if "$tool" bend --length-mm 14 --span-mm 20 --stroke-mm 0.2 --out "$out/b2" > "$out/bad2" 2>&1; then echo "span > length accepted"; exit 1; fi
grep -q 'bend.span' "$out/bad2"
# tensile on a short coarse segment: E and nu in the summary, the curve's columns, a bad strain refused by name
"$tool" tensile --length-mm 10 --particle-radius-mm 0.35 --bond-radius-mm 0.3 --grip-mm 1.5 --strain 0.001 \
  --speed-mm-per-s 20 --out "$out/tensile" > "$out/tlog" 2>&1 || { cat "$out/tlog"; exit 1; }
head -1 "$out/tensile/curve.csv" | grep -q '^grip_travel_m,force_N,stress_Pa,gauge_strain,lateral_strain' || exit 1
python3 - "$out/tensile/summary.json" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
assert s["test"] == "uniaxial_tension" and s["E_Pa"] > 1e6 and 0.0 < s["nu"] < 0.5 and s["E_fit_r2"] > 0.99, s
PY
grep -q '^E  = .* MPa from the gauge strain' "$out/tlog" || { cat "$out/tlog"; exit 1; }
if "$tool" tensile --length-mm 10 --particle-radius-mm 0.35 --grip-mm 4.5 --out "$out/t2" > "$out/tbad" 2>&1; then
  echo "tensile with grips that leave no gauge section accepted"; exit 1; fi
grep -q 'tensile.grip_length' "$out/tbad" || { cat "$out/tbad"; exit 1; }
# shear with frames on a small coarse stalk
"$tool" shear --length-mm 6 --particle-radius-mm 0.35 --stroke-mm 1 --speed-mm-per-s 1000 --frames 2 \
  --frame-size 160 --out "$out/shear" > "$out/slog" 2>&1 || { cat "$out/slog"; exit 1; }
for f in curve.csv breaks.csv summary.json vtk/series.pvd frames.csv; do
  [ -s "$out/shear/$f" ] || { echo "missing shear $f"; cat "$out/slog"; exit 1; }
done
grep -q '"severed"' "$out/shear/summary.json"
grep -q 'paper: 8.62 N' "$out/slog"
# re-render the saved snapshots
"$tool" render "$out/shear" --camera end --color-by damage --width 160 --height 90 --no-movie > "$out/rlog" 2>&1 \
  || { cat "$out/rlog"; exit 1; }
if "$tool" render "$out/nothing-here" > "$out/rbad" 2>&1; then echo "render of a missing folder accepted"; exit 1; fi
# the rig meshes and the tool files
"$tool" mesh --out "$out/meshes" --only shear_blade_pmors > "$out/mlog" 2>&1 || { cat "$out/mlog"; exit 1; }
[ -s "$out/meshes/shear_blade_pmors.stl" ] || { echo "mesh not written"; exit 1; }
"$tool" tool check "$repo/examples/tools/scissor_blade.toml" > "$out/tlog" 2>&1 || { cat "$out/tlog"; exit 1; }
printf 'name = "x"\nmaterial = "steel"\nspeeed = 1\n' > "$out/bad.toml"
if "$tool" tool check "$out/bad.toml" > "$out/tbad" 2>&1; then echo "unknown tool key accepted"; exit 1; fi
grep -q "bad.toml:speeed" "$out/tbad" || { cat "$out/tbad"; exit 1; }
"$tool" crosscheck edem --help > "$out/help"; grep -q -- --torque-feedback "$out/help"
# a sweep of short bending runs as two processes: rows, a rerun that reuses them, a bad sweep file
cat > "$out/sweep.toml" <<'TOML'
protocol = "bend"
metrics = ["F_max_N", "sigma_c_Pa"]
[fixed]
length_mm = 14
stroke_mm = 0.05
speed_mm_per_s = 500
[grid]
span_mm = [10, 11]
TOML
"$tool" sweep "$out/sweep.toml" -j 2 --out "$out/sweep" > "$out/swlog" 2>&1 || { cat "$out/swlog"; exit 1; }
[ "$(wc -l < "$out/sweep/results.csv")" = 3 ] || { cat "$out/sweep/results.csv"; exit 1; }
head -1 "$out/sweep/results.csv" | grep -q '^point,variant,seed,span_mm,F_max_N,sigma_c_Pa,status'
"$tool" sweep "$out/sweep.toml" -j 2 --out "$out/sweep" > "$out/swlog2" 2>&1 || { cat "$out/swlog2"; exit 1; }
grep -q "2 reused" "$out/swlog2" || { cat "$out/swlog2"; exit 1; }
[ "$(wc -l < "$out/sweep/results.csv")" = 3 ]
printf 'protocol = "bend"\n[grid]\nspan = [10]\n' > "$out/badsweep.toml"
if "$tool" sweep "$out/badsweep.toml" > "$out/swbad" 2>&1; then echo "bad sweep option accepted"; exit 1; fi
grep -q "badsweep.toml:grid.span: 'span' is not an option of \`stalklab bend\`" "$out/swbad" || { cat "$out/swbad"; exit 1; }
"$tool" calibrate --help > "$out/help"; grep -q -- --levels-bending "$out/help"
"$tool" validate --help > "$out/help"; grep -q -- --seeds "$out/help"
printf '[bond]\nkn = 1\n' > "$out/badstalk.toml"
if "$tool" bend --stalk "$out/badstalk.toml" > "$out/sbad" 2>&1; then echo "bad stalk file accepted"; exit 1; fi
grep -q "badstalk.toml:bond.kn: unknown key" "$out/sbad" || { cat "$out/sbad"; exit 1; }
if STALKLAB_STALK="$out/badstalk.toml" "$tool" --help > "$out/sbad2" 2>&1; then echo "bad default stalk file accepted"; exit 1; fi
grep -q "stalklab: error: .*badstalk.toml:bond.kn: unknown key" "$out/sbad2" || { cat "$out/sbad2"; exit 1; }
printf '[rind]\nstrength_factor = -2\n' > "$out/badrind.toml"
if "$tool" shear --stalk "$out/badrind.toml" > "$out/rbad" 2>&1; then echo "bad rind table accepted"; exit 1; fi
grep -q "badrind.toml:rind.strength_factor: -2 is out of range" "$out/rbad" || { cat "$out/rbad"; exit 1; }
"$tool" bend --help > "$out/help"; grep -q -- --rind-strength-factor "$out/help"
# a fine zone on a short coarse stalk: its particles are counted in the run's stalk line and its summary; with
# the fcc packing it is refused naming the key
"$tool" shear --length-mm 6 --particle-radius-mm 0.35 --packing random --fine-radius-mm 0.25 --fine-width-mm 1 \
  --fine-transition-mm 0.5 --stroke-mm 0.3 --speed-mm-per-s 1000 --out "$out/fine" > "$out/flog" 2>&1 \
  || { cat "$out/flog"; exit 1; }
grep -q 'of them in the fine zone' "$out/flog" || { cat "$out/flog"; exit 1; }
python3 -c "import json, sys; z = json.load(open(sys.argv[1]))['stalk']['fine_zone']; assert z['particles'] > 0 and z['transition_m'] == 0.0005, z" \
  "$out/fine/summary.json"
# a cutting zone (protocols = "cutting", as calibrate targets writes it): shear builds it, bend runs the coarse body
cat > "$out/cutzone.toml" <<'TOML'
[stalk]
length_mm = 14
particle_radius_mm = 0.35
packing = "random"
[fine_zone]
particle_radius_mm = 0.25
width_mm = 1
transition_mm = 0.5
protocols = "cutting"
TOML
"$tool" bend --stalk "$out/cutzone.toml" --span-mm 10 --stroke-mm 0.1 --speed-mm-per-s 500 --out "$out/cutbend" \
  > "$out/cblog" 2>&1 || { cat "$out/cblog"; exit 1; }
grep -q 'cutting fine zone left out' "$out/cblog" || { echo "bend built a cutting zone"; cat "$out/cblog"; exit 1; }
python3 -c "import json, sys; assert 'fine_zone' not in json.load(open(sys.argv[1]))['stalk']" "$out/cutbend/summary.json"
"$tool" shear --stalk "$out/cutzone.toml" --stroke-mm 0.3 --speed-mm-per-s 1000 --out "$out/cutshear" > "$out/cslog" 2>&1 \
  || { cat "$out/cslog"; exit 1; }
python3 -c "import json, sys; assert json.load(open(sys.argv[1]))['stalk']['fine_zone']['particles'] > 0" "$out/cutshear/summary.json"
if "$tool" shear --packing fcc --fine-radius-mm 0.1 --out "$out/f2" > "$out/fbad" 2>&1; then echo "fcc fine zone accepted"; exit 1; fi
grep -q 'stalk.fine_radius' "$out/fbad" || { cat "$out/fbad"; exit 1; }
# compare: two tiny designs (short coarse stalk, fast blade) as two processes, the ranked table and the report
# folder, a rerun that reuses both runs; a malformed design is refused naming file:key
cat > "$out/tiny_a.toml" <<'TOML'
[design]
name = "tiny_a"
description = "a fast blade onto an anvil on a short coarse stalk"
[stalk]
length_mm = 10
particle_radius_mm = 0.45
[scenario]
max_time_ms = 6
settle_ms = 0.5
observe_after_severance_ms = 1
[[tools]]
name = "blade"
[tools.mesh]
generator = "straight_blade"
width_mm = 8
height_mm = 6
[tools.world_from_tool]
translation_mm = [5, 0, 2.04]
[tools.motion]
type = "linear"
direction = [0, 0, -1]
speed_mm_per_s = 1000
delay = 0.001
distance_mm = 3.88
[[tools]]
name = "anvil"
[tools.mesh]
generator = "anvil"
length_mm = 4
width_mm = 10
thickness_mm = 2
top_z_mm = -1.84
[tools.world_from_tool]
translation_mm = [5, 0, 0]
TOML
sed -e 's/tiny_a/tiny_b/' -e 's/speed_mm_per_s = 1000/speed_mm_per_s = 800/' "$out/tiny_a.toml" > "$out/tiny_b.toml"
"$tool" compare "$out/tiny_a.toml" "$out/tiny_b.toml" -j 2 --frames 1 --out "$out/cmp" > "$out/clog" 2>&1 || { cat "$out/clog"; exit 1; }
[ "$(wc -l < "$out/cmp/results.csv")" = 3 ] || { cat "$out/cmp/results.csv"; exit 1; }
head -1 "$out/cmp/results.csv" | grep -q '^rank,design,severed,time_at_severance_ms,travel_at_severance_mm,peak_cutting_force_N'
grep -q 'Ranking rule: severed first' "$out/cmp/report.md"
grep -q "wrote $out/cmp (results.csv, report.md" "$out/clog"
ls "$out"/cmp/designs/tiny_a_*/summary.json "$out"/cmp/designs/tiny_b_*/series.csv > /dev/null
"$tool" compare "$out/tiny_a.toml" "$out/tiny_b.toml" -j 2 --frames 1 --out "$out/cmp" > "$out/clog2" 2>&1 || { cat "$out/clog2"; exit 1; }
grep -c "already done in" "$out/clog2" | grep -q 2 || { cat "$out/clog2"; exit 1; }
# --packings 2: the first packings are those runs (reused), the second ones run on the next seed; every design's
# row gives the mean and 95 % interval over its two packings and a tie group
"$tool" compare "$out/tiny_a.toml" "$out/tiny_b.toml" -j 2 --frames 1 --packings 2 --out "$out/cmp" > "$out/clog3" 2>&1 ||
  { cat "$out/clog3"; exit 1; }
grep -c "already done in" "$out/clog3" | grep -q 2 || { cat "$out/clog3"; exit 1; }
ls -d "$out"/cmp/designs/tiny_a_p2_* "$out"/cmp/designs/tiny_b_p2_* > /dev/null
python3 - "$out/cmp/results.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 2, rows
for r in rows:
    assert r["packings"] == "2" and r["interval_source"] == "2 packings" and r["tie_group"] in ("1", "2"), r
    lo, hi, m = (float(r["peak_cutting_force_N_" + k]) for k in ("ci95_low", "ci95_high", "mean"))
    assert lo <= m <= hi, r
PY
grep -q "mean over 2 packings" "$out/cmp/report.md" || { cat "$out/cmp/report.md"; exit 1; }
sed -e 's/^width_mm = 8/width_mm = -8/' "$out/tiny_a.toml" > "$out/bad_design.toml"
if "$tool" compare "$out/bad_design.toml" --out "$out/cmpbad" > "$out/cbad" 2>&1; then echo "bad design accepted"; exit 1; fi
grep -q "bad_design.toml:tools\[0\].mesh.width_mm" "$out/cbad" || { cat "$out/cbad"; exit 1; }
if "$tool" pick "$out/tiny_a.toml" --grip-force-n 3 --out "$out/pbad" > "$out/pbad.log" 2>&1; then echo "grip force without a gripper accepted"; exit 1; fi
grep -q -- "--grip-force-n: design 'tiny_a' has no gripper" "$out/pbad.log" || { cat "$out/pbad.log"; exit 1; }
# gap diagnose: bad input is refused before any engine run, naming what would be valid.
manifest="$(dirname "$0")/../examples/gap/blind_example/manifest.csv"
if "$tool" gap diagnose "$manifest" --effects moisture --out "$out/gap" > "$out/gapbad.log" 2>&1; then
  echo "gap diagnose --effects moisture accepted"; exit 1; fi
grep -q "valid are geometry, covariate:NAME" "$out/gapbad.log" || { cat "$out/gapbad.log"; exit 1; }
if "$tool" gap diagnose "$manifest" --calibrate-on batch=Z --out "$out/gap" > "$out/gapbad2.log" 2>&1; then
  echo "gap diagnose --calibrate-on batch=Z accepted"; exit 1; fi
grep -q "values present: A, B, C" "$out/gapbad2.log" || { cat "$out/gapbad2.log"; exit 1; }
echo "cli smoke: ok"
