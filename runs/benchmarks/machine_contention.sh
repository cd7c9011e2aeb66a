#!/usr/bin/env bash
# The ceiling of 2-rank parallel efficiency on this machine: two processes that share nothing
# (no MPI, no data) run the same kernel, pinned to cores 0 and 1, first each alone and then both
# at once. Prints each process's rate and the ratio together / alone; the slower of the two bounds
# what any 2-rank run whose step waits for both ranks can reach. Kernels: compute (multiply-adds
# in registers and L1) and triad (STREAM's a = b + 3 c, 480 MB per pass). -march=native build.
#   bash runs/benchmarks/machine_contention.sh [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-2}
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "machine_contention: ROUNDS must be a positive integer, got '$rounds'" >&2; exit 2; }
[ "$(nproc)" -ge 2 ] || { echo "machine_contention: needs 2 cores, this machine has $(nproc)" >&2; exit 2; }
cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DMSS_NATIVE=ON -DMSS_TESTS=OFF -DMSS_BENCHMARKS=ON > /dev/null
cmake --build build-native -j "$(nproc)" --target mss-contention-probe > /dev/null
probe=build-native/mss-contention-probe
directory=$(mktemp -d /tmp/mss-contention.XXXXXX)
trap 'rm -rf "$directory"' EXIT
mean() { awk '{ print $3 }' | tr -d ','; }
for kernel in compute triad; do
  for round in $(seq "$rounds"); do
    alone0=$(taskset -c 0 "$probe" "$kernel" | mean)
    alone1=$(taskset -c 1 "$probe" "$kernel" | mean)
    taskset -c 0 "$probe" "$kernel" > "$directory/0" &
    taskset -c 1 "$probe" "$kernel" > "$directory/1"
    wait
    together0=$(mean < "$directory/0")
    together1=$(mean < "$directory/1")
    /usr/bin/python3 - "$kernel" "$round" "$alone0" "$alone1" "$together0" "$together1" <<'PY'
import sys
kernel, round_ = sys.argv[1:3]
a0, a1, t0, t1 = (float(v) for v in sys.argv[3:7])
unit = "Gflop/s" if kernel == "compute" else "GB/s"
print("%-7s round %s: alone core 0 %.2f, core 1 %.2f %s; together %.2f and %.2f: %.0f %% and %.0f %% of alone, "
      "slower one %.0f %%" % (kernel, round_, a0, a1, unit, t0, t1, 100 * t0 / a0, 100 * t1 / a1,
                              100 * min(t0 / a0, t1 / a1)))
PY
  done
done
