#!/usr/bin/env bash
# Strong and weak scaling of explicit steps (velocity Verlet, volume correction at nu = 0.4999,
# ghost exchange included) at 1 and 2 ranks, -march=native build. Strong: 100^3 = 1,000,000
# particles; weak: 512,000 particles per rank (80^3 at 1 rank, 80 x 80 x 160 at 2). Prints the time
# per step from the TSStep event, and the efficiencies.
#   bash runs/benchmarks/benchmark_scaling.sh [STEPS [REPEATS]]
set -euo pipefail
cd "$(dirname "$0")/../.."
steps=${1:-100}
repeats=${2:-3}
[[ "$steps" =~ ^[1-9][0-9]*$ ]] || { echo "benchmark_scaling: STEPS must be a positive integer, got '$steps'" >&2; exit 2; }
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || { echo "benchmark_scaling: REPEATS must be a positive integer, got '$repeats'" >&2; exit 2; }
cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DMSS_NATIVE=ON -DMSS_TESTS=OFF -DMSS_BENCHMARKS=ON > /dev/null
cmake --build build-native -j "$(nproc)" > /dev/null
directory=$(mktemp -d /tmp/mss-scaling-benchmark.XXXXXX)
launcher=(mpiexec --quiet --oversubscribe)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
ms() { awk "BEGIN { printf \"%.2f\", $1 * 1e3 }"; }
measure() { # ranks cells -> seconds per step and particles
  "${launcher[@]}" -n "$1" build-native/mss run runs/benchmarks/explicit_step.yaml -lattice_cells "$2" \
    -ts_max_steps "$steps" -output_dir "$directory/run" -output_overwrite true -log_view > "$directory/log.txt"
  /usr/bin/python3 - "$directory" <<'PY'
import json, re, sys
d = sys.argv[1]
summary = json.load(open(d + "/run/summary.json"))
m = re.search(r"^TSStep\s+(\d+)\s+\S+\s+(\S+)", open(d + "/log.txt").read(), re.M)
print("%.6e %d" % (float(m.group(2)) / int(m.group(1)), summary["particles"]))
PY
}
# REPEATS rounds (default 3), each running the four configurations one after the other; every
# round is printed with its own efficiencies, then the fastest run of each configuration (on a
# shared machine other tenants only ever slow a run down) and the median of the rounds.
rounds=()
for round in $(seq "$repeats"); do
  read -r strong1 particles1 <<< "$(measure 1 99,99,99)"
  read -r strong2 particles2 <<< "$(measure 2 99,99,99)"
  read -r weak1 weak_particles1 <<< "$(measure 1 79,79,79)"
  read -r weak2 weak_particles2 <<< "$(measure 2 79,79,159)"
  rounds+=("$strong1 $strong2 $weak1 $weak2")
  echo "round $round: strong 1 rank $(ms "$strong1") / 2 ranks $(ms "$strong2") ms," \
    "weak 1 rank $(ms "$weak1") / 2 ranks $(ms "$weak2") ms"
done
/usr/bin/python3 - "$particles1" "$weak_particles1" "$weak_particles2" "${rounds[@]}" <<'PY'
import statistics, sys
n1, m1, m2 = (int(v) for v in sys.argv[1:4])
rounds = [[float(v) for v in r.split()] for r in sys.argv[4:]]
s1, s2, w1, w2 = (min(r[i] for r in rounds) for i in range(4))
print("strong scaling, %d particles, fastest of %d: 1 rank %.2f ms/step (%.1f ns/particle-step), 2 ranks "
      "%.2f ms/step: speed-up %.2f, efficiency %.0f %%" % (n1, len(rounds), s1 * 1e3, s1 / n1 * 1e9, s2 * 1e3,
                                                         s1 / s2, 100 * s1 / (2 * s2)))
print("weak scaling, fastest of %d: 1 rank %d particles %.2f ms/step, 2 ranks %d particles %.2f ms/step: "
      "efficiency %.0f %%" % (len(rounds), m1, w1 * 1e3, m2, w2 * 1e3, 100 * w1 / w2))
print("median of the rounds' own efficiencies: strong %.0f %%, weak %.0f %%"
      % (100 * statistics.median(r[0] / (2 * r[1]) for r in rounds),
         100 * statistics.median(r[2] / r[3] for r in rounds)))
PY
rm -rf "$directory"
