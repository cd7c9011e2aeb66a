#!/usr/bin/env bash
# Explicit step cost of mss against LAMMPS on the same 64,000-particle cubic lattice, in one
# invocation: LAMMPS (Debian lammps) runs ../shared/peers/lammps-lattice.in (13 harmonic bonds per
# atom, velocity Verlet, no volume term); mss runs runs/benchmarks/explicit_step.yaml (springs of
# the hybrid model plus the volume correction at nu = 0.4999, velocity Verlet through mss's
# own TS type verlet, ghost exchange included), with the README's build (build/: the portable Release
# build of .ci/setup, whose hot loop picks the processor's best instruction set at run time), at
# 64,000 particles and at 10^6 particles (99^3 cells, 100 steps), the three alternating. Prints
# ns per particle-step for both and their ratio. One rank each.
#   bash runs/benchmarks/benchmark_explicit_vs_lammps.sh [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/../.."
repeats=${1:-3}
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || { echo "benchmark_explicit_vs_lammps: REPEATS must be a positive integer, got '$repeats'" >&2; exit 2; }
peer=../shared/peers/lammps-lattice.in
[ -f "$peer" ] || { echo "benchmark: $peer not found (the shared/ folder beside the checkout)" >&2; exit 2; }
command -v lmp > /dev/null || { echo "benchmark: LAMMPS (lmp) not found: apt-get install lammps" >&2; exit 2; }
[ -f build/CMakeCache.txt ] || { echo "benchmark: build/ not found: make the README's build first (bash .ci/setup)" >&2; exit 2; }
cmake --build build -j "$(nproc)" --target mss > /dev/null
directory=$(mktemp -d /tmp/mss-explicit-benchmark.XXXXXX)
launcher=(mpiexec --quiet -n 1)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)

# One mss run (extra options in "$@"): ns per particle-step of the step and of the force alone.
mss_run() {
  rm -rf "$directory/mss"
  "${launcher[@]}" build/mss run runs/benchmarks/explicit_step.yaml -output_dir "$directory/mss" \
    -log_view "$@" > "$directory/mss.txt"
  /usr/bin/python3 - "$directory" <<'PY'
import json, re, sys
d = sys.argv[1]
summary = json.load(open(d + "/mss/summary.json"))
log = open(d + "/mss.txt").read()
def event(name):
    m = re.search(r"^%s\s+(\d+)\s+\S+\s+(\S+)" % name, log, re.M)
    return int(m.group(1)), float(m.group(2))
steps, step_seconds = event("TSStep")
calls, force_seconds = event("MssForce")
n = summary["particles"]
print("%.2f %.2f %d %d %s" % (step_seconds / steps / n * 1e9, force_seconds / calls / n * 1e9, steps, n,
                              summary.get("simd", "?")))
PY
}

# Alternating runs, REPEATS of each (default 3); the fastest run of each program is the figure
# (on a shared machine other tenants only ever slow a run down), every run is printed.
best_lammps="" best_mss="" best_force="" best_large="" best_large_force=""
for run in $(seq "$repeats"); do
  (cd "$directory" && lmp -in "$OLDPWD/$peer" -var n 40 -log none -screen lammps.txt > /dev/null)
  lammps=$(awk '/^Loop time of/ { printf "%.2f", $4 / $9 / $12 * 1e9 }' "$directory/lammps.txt")
  atoms=$(awk '/^Loop time of/ { print $12 }' "$directory/lammps.txt")
  rm -rf "$directory/mss"
  read -r mss force steps particles simd <<< "$(mss_run)"
  echo "run $run: LAMMPS ${lammps} ns per atom-step, mss ${mss} ns per particle-step (force ${force} ns)"
  if [ -z "$best_lammps" ] || awk "BEGIN { exit !($lammps < $best_lammps) }"; then best_lammps=$lammps; fi
  if [ -z "$best_mss" ] || awk "BEGIN { exit !($mss < $best_mss) }"; then best_mss=$mss best_force=$force; fi
  read -r large large_force large_steps large_particles simd <<< "$(mss_run -lattice_cells 99,99,99 -ts_max_steps 100)"
  echo "run $run: mss 10^6 ${large} ns per particle-step (force ${large_force} ns)"
  if [ -z "$best_large" ] || awk "BEGIN { exit !($large < $best_large) }"; then best_large=$large best_large_force=$large_force; fi
done
echo "LAMMPS  : ${best_lammps} ns per atom-step, fastest of $repeats ($atoms atoms, 13 bonds per atom, no volume term)"
echo "mss     : ${best_mss} ns per particle-step, fastest of $repeats ($particles particles, $steps steps, $simd hot loop; force evaluation alone ${best_force} ns)"
/usr/bin/python3 -c "print('ratio   : mss is %.2fx faster than LAMMPS per particle-step' % ($best_lammps / $best_mss))"
echo "mss 10^6: ${best_large} ns per particle-step, fastest of $repeats ($large_particles particles, $large_steps steps, $simd hot loop; force evaluation alone ${best_large_force} ns)"
rm -rf "$directory"
