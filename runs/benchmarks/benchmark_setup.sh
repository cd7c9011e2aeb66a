#!/usr/bin/env bash
# Set-up cost of a 10-million-cell lattice: generation, METIS partition (blocks of cells), ghost and
# natural-order set-up, and the peak resident memory per rank.
#   bash runs/benchmarks/benchmark_setup.sh [RANKS]
set -euo pipefail
cd "$(dirname "$0")/../.."
ranks=${1:-2}
directory=$(mktemp -d /tmp/mss-setup-benchmark.XXXXXX)
launcher=(mpiexec --quiet --oversubscribe)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
/usr/bin/time -f "peak resident memory of the largest rank: %M kB, wall %e s" \
  "${launcher[@]}" -n "$ranks" build/mss run runs/benchmarks/ten_million_cells.yaml -output_dir "$directory" \
  -output_overwrite true 2>&1 | grep -E "particles on|peak resident|ok:"
rm -rf "$directory"
