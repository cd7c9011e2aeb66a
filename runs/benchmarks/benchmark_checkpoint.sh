#!/usr/bin/env bash
# Checkpoint write time for a 1,030,301-particle state at 2 ranks (parallel HDF5, collective
# writes, fsync and rename included). Prints every checkpoint line and the mean.
#   bash runs/benchmarks/benchmark_checkpoint.sh [RANKS]
set -euo pipefail
cd "$(dirname "$0")/../.."
ranks=${1:-2}
directory=$(mktemp -d /tmp/mss-checkpoint-benchmark.XXXXXX)
launcher=(mpiexec --quiet --oversubscribe)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
"${launcher[@]}" -n "$ranks" build/mss run runs/benchmarks/checkpoint_1m.yaml -output_dir "$directory" \
  -output_overwrite true | tee "$directory/log.txt" | grep "checkpoint\|particles on"
awk '/mss: checkpoint/ { for (i = 1; i <= NF; ++i) if ($i == "in") { sum += $(i + 1); n += 1 } }
     END { printf "checkpoint write: mean %.3f s over %d checkpoints (%d ranks)\n", sum / n, n, '"$ranks"' }' \
  "$directory/log.txt"
rm -rf "$directory"
