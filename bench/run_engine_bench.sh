#!/usr/bin/env bash
# Engine throughput on the peer benchmark case, side by side with the peers in one run (machines here differ by up
# to 4x, so only ratios measured together mean anything). Alternating runs (less sensitive to the machine's drift),
# medians. Per StalkLab build: its vector kernel on 1 and 2 threads, the scalar bond law on 1 thread, and one run on
# 3 threads for the state hash (it must be the same on 1, 2 and 3 threads). LAMMPS central springs (serial) runs in
# the same loop when `lmp` and ../shared/peers are there (WITH_PEERS=1 bash scripts/setup.sh installs it).
#   bash bench/run_engine_bench.sh                       # REPS=5 STEPS=2000 LSTEPS=5000
#   TOOLS="build/stalklab build-avx2/stalklab" bash bench/run_engine_bench.sh   # two builds in one run
#   SCALING=1 bash bench/run_engine_bench.sh              # then the size scaling of the first build
# Build an AVX2 kernel on an AVX-512 machine with: cmake -S . -B build-avx2 -G Ninja -DSTALKLAB_MARCH=x86-64-v3
set -euo pipefail
cd "$(dirname "$0")/.."
TOOLS=${TOOLS:-./build/stalklab}
REPS=${REPS:-5}
STEPS=${STEPS:-2000}
LSTEPS=${LSTEPS:-5000}
PEERS_DIR=${PEERS_DIR:-../shared/peers}
out=$(mktemp)
trap 'rm -f "$out"; [ -n "${lwork:-}" ] && rm -rf "$lwork"' EXIT

lwork=""
if command -v lmp > /dev/null && [ -f "$PEERS_DIR/lammps_bench.in" ]; then
  lwork=$(mktemp -d)
  cp "$PEERS_DIR/gen_stalk.py" "$PEERS_DIR/lammps_bench.in" "$lwork/"
  (cd "$lwork" && /usr/bin/python3 gen_stalk.py > /dev/null)
else
  echo "LAMMPS peer not run: lmp or $PEERS_DIR/lammps_bench.in missing (WITH_PEERS=1 bash scripts/setup.sh)"
fi
lammps() {  # one serial LAMMPS run; appends its particle-steps/s as a JSON line
  (cd "$lwork" && lmp -in lammps_bench.in -var nsteps "$LSTEPS" -var dt 1e-7 -var tag bench -log log.lammps > /dev/null)
  /usr/bin/python3 - "$lwork/log.lammps" >> "$out" <<'PY'
import json, re, sys
m = re.search(r'Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms', open(sys.argv[1]).read())
t, procs, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
print(json.dumps({"tool": "LAMMPS central springs", "kernel": "peer", "threads": procs,
                  "particle_steps_per_s": atoms * steps / t, "state_hash": ""}))
PY
}
stalklab() {  # tool threads [extra flags]
  local tool=$1 t=$2; shift 2
  "$tool" bench engine --threads "$t" --steps "$STEPS" --json "$@" |
    /usr/bin/python3 -c 'import json,sys; r=json.loads(sys.stdin.read()); r["tool"]=sys.argv[1]; print(json.dumps(r))' "$tool" >> "$out"
}

echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//') x $(nproc); \
flags: $(grep -o 'avx512f\|avx2' /proc/cpuinfo | sort -u | tr '\n' ' ')"
for rep in $(seq 1 "$REPS"); do
  for tool in $TOOLS; do
    stalklab "$tool" 1
    stalklab "$tool" 2
    stalklab "$tool" 1 --scalar
    [ "$rep" = 1 ] && stalklab "$tool" 3
  done
  [ -n "$lwork" ] && lammps
  echo "rep $rep of $REPS done" >&2
done

/usr/bin/python3 - "$out" <<'PY'
import json, statistics, sys
runs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
def median(tool, kernel_is_scalar, threads):
    v = [r["particle_steps_per_s"] for r in runs if r["tool"] == tool and r["threads"] == threads
         and (r["kernel"] == "scalar") == kernel_is_scalar]
    return (statistics.median(v), min(v), max(v), len(v)) if v else None
lmp = median("LAMMPS central springs", False, 1)
print("| code | path | threads | particle-steps/s, median (min-max, runs) | / LAMMPS 1 core | 2-thread speed-up |")
print("|---|---|---:|---|---:|---:|")
if lmp:
    print(f"| LAMMPS central springs | serial | 1 | {lmp[0]:.3e} ({lmp[1]:.2e}-{lmp[2]:.2e}, {lmp[3]}) | 1.00 | |")
for tool in dict.fromkeys(r["tool"] for r in runs if r["kernel"] != "peer"):
    kernels = {r["kernel"] for r in runs if r["tool"] == tool}
    vector = sorted(k for k in kernels if k != "scalar")
    for scalar, name in ((False, vector[0] if vector else "scalar"), (True, "scalar")):
        one = median(tool, scalar, 1)
        if not one or (scalar and not vector):
            continue
        for t in (1, 2):
            m = median(tool, scalar, t)
            if not m:
                continue
            ratio = f"{m[0] / lmp[0]:.2f}" if lmp else "n/a"
            speedup = f"{m[0] / one[0]:.2f}" if t == 2 else ""
            print(f"| StalkLab {tool} | {name} | {t} | {m[0]:.3e} ({m[1]:.2e}-{m[2]:.2e}, {m[3]}) | {ratio} | {speedup} |")
    hashes = {t: sorted({r["state_hash"] for r in runs if r["tool"] == tool and r["threads"] == t
                         and r["kernel"] != "scalar"}) for t in (1, 2, 3)}
    same = len({h for hs in hashes.values() for h in hs}) == 1
    print(f"\n{tool}: state hashes on 1, 2, 3 threads: {hashes} -> {'the same' if same else 'DIFFERENT'}")
PY
if [ "${SCALING:-0}" = 1 ]; then
  tool=${TOOLS%% *}
  echo "size scaling (2 threads, $tool):"
  "$tool" bench engine --threads 2 --steps "$STEPS" --scaling
fi
