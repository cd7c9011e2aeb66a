#!/usr/bin/env bash
# Strong and weak scaling of explicit steps (velocity Verlet, volume correction at nu = 0.4999,
# ghost exchange included) at 1 and 2 ranks, -march=native build. Strong: 100^3 = 1,000,000
# particles; weak: 512,000 particles per rank (80^3 at 1 rank, 80 x 80 x 160 at 2). Prints the time
# per step from the TSStep event, and the efficiencies.
#   bash runs/benchmarks/benchmark_scaling.sh [STEPS]
set -euo pipefail
cd "$(dirname "$0")/../.."
steps=${1:-100}
cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DMSS_NATIVE=ON -DMSS_TESTS=OFF > /dev/null
cmake --build build-native -j "$(nproc)" > /dev/null
directory=$(mktemp -d /tmp/mss-scaling-benchmark.XXXXXX)
launcher=(mpiexec --quiet --oversubscribe)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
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
read -r strong1 particles1 <<< "$(measure 1 99,99,99)"
read -r strong2 particles2 <<< "$(measure 2 99,99,99)"
read -r weak1 weak_particles1 <<< "$(measure 1 79,79,79)"
read -r weak2 weak_particles2 <<< "$(measure 2 79,79,159)"
/usr/bin/python3 - <<PY
s1, s2, w1, w2 = $strong1, $strong2, $weak1, $weak2
n1, n2, m1, m2 = $particles1, $particles2, $weak_particles1, $weak_particles2
print("strong scaling, %d particles: 1 rank %.2f ms/step (%.1f ns/particle-step), 2 ranks %.2f ms/step: "
      "speed-up %.2f, efficiency %.0f %%" % (n1, s1 * 1e3, s1 / n1 * 1e9, s2 * 1e3, s1 / s2, 100 * s1 / (2 * s2)))
print("weak scaling: 1 rank %d particles %.2f ms/step, 2 ranks %d particles %.2f ms/step: efficiency %.0f %%"
      % (m1, w1 * 1e3, m2, w2 * 1e3, 100 * w1 / w2))
PY
rm -rf "$directory"
