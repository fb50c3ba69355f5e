#!/usr/bin/env bash
# An AddressSanitizer + UndefinedBehaviorSanitizer build of the whole project (GCC) in build-asan/, and its suite
# without the heavy and Slurm tests, with leak detection on. Any report fails the test that triggered it.
#   bash scripts/sanitize.sh                 # configure, build, ctest -LE 'heavy|slurm|python'
#   bash scripts/sanitize.sh -L fast         # extra arguments go to ctest (here: only the fast tests)
#   SANITIZE_JOBS=2 bash scripts/sanitize.sh # parallel build and test jobs (default: all CPUs)
#   SANITIZE_BUILD_ONLY=1 bash scripts/sanitize.sh
#   SANITIZE_TARGETS="fuzz_replay_curve test_gap_data" bash scripts/sanitize.sh -R 'fuzz_replay|GapData'
#                                            # build only these targets (then select their tests with -R)
# RelWithDebInfo (the project's -O3 plus -g): the engine tests stay affordable and the reports carry lines.
# docs/fuzzing.md explains what it checks and what it found.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${SANITIZE_BUILD_DIR:-build-asan}
jobs=${SANITIZE_JOBS:-$(nproc)}
san="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=g++ "${launcher[@]}" \
  -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san" -DCMAKE_SHARED_LINKER_FLAGS="$san" \
  -DSTALKLAB_BUILD_BENCH=ON -DSTALKLAB_FUZZ=OFF > "$dir.configure.log" 2>&1 || { cat "$dir.configure.log"; exit 1; }
rm -f "$dir.configure.log"
read -r -a targets <<< "${SANITIZE_TARGETS:-all}"
cmake --build "$dir" -j "$jobs" --target "${targets[@]}"
[ "${SANITIZE_BUILD_ONLY:-0}" = 1 ] && exit 0

# halt_on_error: the first report ends the test (and fails it); detect_leaks: LeakSanitizer at exit.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_init_order=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/scripts/sanitize-lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# Sanitized code runs several times slower: the suite's own timeouts are scaled. The Python test is left out: the
# interpreter is not instrumented, and the ASan runtime must come first in a process (it refuses to load the module).
ctest --test-dir "$dir" -LE 'heavy|slurm|python' -j "$jobs" --timeout 3000 --output-on-failure "$@"
