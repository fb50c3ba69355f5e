#!/usr/bin/env bash
# Builds the libFuzzer targets of the file parsers (tests/fuzz, docs/fuzzing.md) with clang, ASan and UBSan in
# build-fuzz/ and runs each for FUZZ_RUNS executions, then prints one row per target: executions, crashes (crash
# and sanitizer reports, uncaught exceptions, error messages that do not name the file), hangs (an input over
# -timeout=2 s), leaks and out-of-memory inputs (-rss_limit_mb=2048, also one allocation over 2 GiB).
#   bash bench/run_fuzz.sh                    # every target, 1e6 executions each
#   FUZZ_RUNS=100000 bash bench/run_fuzz.sh   # shorter
#   bash bench/run_fuzz.sh curve tool_toml    # some targets
# FUZZ_BUILD_DIR (build-fuzz), FUZZ_NO_BUILD=1 (run what is built), FUZZ_BUILD_ONLY=1, FUZZ_JOBS (build jobs, default all CPUs), FUZZ_RESTARTS (after a finding libFuzzer
# stops; the run restarts up to this many times with the rest of the executions, default 3), FUZZ_MAX_TIME (seconds
# per target, a cap on top of FUZZ_RUNS: the table then shows the executions done; default 0, no cap).
# Findings land in build-fuzz/fuzz-work/TARGET/artifacts/ (crash-*, timeout-*, leak-*, oom-*); reproduce one with
# build-fuzz/tests/fuzz/fuzz_TARGET FILE, and once fixed commit it under tests/fuzz/regressions/TARGET/ so the
# default suite replays it (ctest -R fuzz_replay). The corpus libFuzzer grows stays in build-fuzz/fuzz-work/.
# Exit status 1 when any target had a finding.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${FUZZ_BUILD_DIR:-build-fuzz}
runs=${FUZZ_RUNS:-1000000}
jobs=${FUZZ_JOBS:-$(nproc)}
restarts=${FUZZ_RESTARTS:-3}
max_time=${FUZZ_MAX_TIME:-0}
all=(mesh_stl mesh_obj mesh_ply mesh_gltf tool_toml design_toml stalk_toml sweep_toml design_table curve manifest)
targets=("${all[@]}")
[ $# -gt 0 ] && targets=("$@")
command -v clang++ > /dev/null || { echo "run_fuzz: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

# Debug (assertions on, Eigen's bounds checks included) at -O1: the parsers' own checks fire under the fuzzer.
san="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
if [ "${FUZZ_NO_BUILD:-0}" != 1 ]; then
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" \
    -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" -DCMAKE_CXX_FLAGS="$san" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DSTALKLAB_FUZZ=ON -DSTALKLAB_BUILD_TESTS=OFF \
    > "$dir.configure.log" 2>&1 || { cat "$dir.configure.log"; exit 1; }
  rm -f "$dir.configure.log"
  cmake --build "$dir" -j "$jobs" --target "${targets[@]/#/fuzz_}"
fi
[ "${FUZZ_BUILD_ONLY:-0}" = 1 ] && exit 0

export ASAN_OPTIONS="detect_leaks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/scripts/sanitize-lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
rows=()
status=0
for t in "${targets[@]}"; do
  work=$dir/fuzz-work/$t
  rm -rf "$work/artifacts"  # this run's findings only (the grown corpus stays)
  mkdir -p "$work/corpus" "$work/artifacts"
  log=$work/fuzz.log
  : > "$log"
  done_runs=0
  try=0
  start=$SECONDS
  while [ "$done_runs" -lt "$runs" ] && [ "$try" -le "$restarts" ]; do
    left=$((runs - done_runs))
    time_arg=()
    if [ "$max_time" -gt 0 ]; then
      time_left=$((max_time - (SECONDS - start)))
      [ "$time_left" -le 0 ] && break
      time_arg=(-max_total_time="$time_left")
    fi
    # The first folder collects the inputs libFuzzer finds; the committed seeds and reproducers are read only.
    set +e
    "$dir/tests/fuzz/fuzz_$t" -runs="$left" "${time_arg[@]}" -timeout=2 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$work/artifacts/" "$work/corpus" "tests/fuzz/corpus/$t" \
      $( [ -d "tests/fuzz/regressions/$t" ] && echo "tests/fuzz/regressions/$t" ) > "$work/last.log" 2>&1
    rc=$?
    set -e
    cat "$work/last.log" >> "$log"
    n=$(grep -o '^stat::number_of_executed_units: [0-9]*' "$work/last.log" | awk '{print $2}' | tail -1)
    [ -z "$n" ] && n=$(grep -o '^#[0-9]*' "$work/last.log" | tr -d '#' | tail -1)
    done_runs=$((done_runs + ${n:-0}))
    [ "$rc" -eq 0 ] && break
    try=$((try + 1))
  done
  count() { find "$work/artifacts" -name "$1-*" | wc -l; }
  crashes=$(( $(count crash) + $(count deadly) )); hangs=$(count timeout); leaks=$(count leak); ooms=$(count oom)
  [ $((crashes + hangs + leaks + ooms)) -gt 0 ] && status=1
  rows+=("$(printf '%-14s %12s %8s %8s %8s %8s' "$t" "$done_runs" "$crashes" "$hangs" "$leaks" "$ooms")")
  echo "run_fuzz: $t: $done_runs executions, $crashes crashes, $hangs hangs, $leaks leaks, $ooms ooms ($log)"
done
echo
printf '%-14s %12s %8s %8s %8s %8s\n' target executions crashes hangs leaks ooms
printf '%s\n' "${rows[@]}"
echo "(inputs that failed: $dir/fuzz-work/TARGET/artifacts/)"
exit $status
