#!/usr/bin/env bash
# The main job on a fresh machine: install, build, then `stalklab compare`: the bundled cutter designs
# (examples/designs/) in the picking pose on the default calibrated stalk, ranked, with a report folder.
# Extra arguments go to `stalklab compare` (e.g. --quick, --out DIR, -j N, design files).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/stalklab compare "$@"
