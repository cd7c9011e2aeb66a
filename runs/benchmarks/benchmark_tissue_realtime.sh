#!/usr/bin/env bash
# Real time on the tissue sample (runs/benchmarks/tissue_sample.yaml: 1,000 cells of 1 cm, 10 s
# simulated) with the README's build (build/, the portable Release build of .ci/setup), default
# integrator and step, at 1 and 2 ranks, for E = 20 kPa at nu = 0.4999, 0.49, 0.49999 and for
# E = 400 kPa at nu = 0.3; with --verlet also velocity Verlet at nu = 0.4999 (about a minute).
# The paper reports 2.88 s on 8 cores for 10 s on 1,000 elements. Prints a table.
#   bash runs/benchmarks/benchmark_tissue_realtime.sh [--verlet]
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -f build/CMakeCache.txt ] || { echo "benchmark: build/ not found: make the README's build first (bash .ci/setup)" >&2; exit 2; }
cmake --build build -j "$(nproc)" --target mss > /dev/null
/usr/bin/python3 runs/benchmarks/tissue_realtime.py build/mss "$@"
