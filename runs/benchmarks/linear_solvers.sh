#!/usr/bin/env bash
# The linear solver of static solves at nu = 0.4999: the default direct solver (MUMPS) against
# CG + GAMG (rigid-body near-null space), on the 10 % bonded compression of an n^3 block, in
# 10 load steps. Prints Newton and linear iterations and the solve time for each.
#   bash runs/benchmarks/linear_solvers.sh [RANKS] [SIZES...]
set -euo pipefail
cd "$(dirname "$0")/../.."
ranks=${1:-1}
shift || true
sizes=${*:-8 16 24}
launcher=(mpiexec --quiet --oversubscribe)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
directory=$(mktemp -d /tmp/mss-solver-benchmark.XXXXXX)
printf "%6s %10s %-28s %8s %8s %8s %10s %s\n" cells particles solver newton linear rejected solve_s status
for n in $sizes; do
  for solver in "default" "-ksp_type cg -pc_type gamg -ksp_rtol 1e-10 -ksp_max_it 2000"; do
    options=()
    [ "$solver" != default ] && read -r -a options <<< "$solver"
    "${launcher[@]}" -n "$ranks" build/mss run runs/compression.yaml -output_dir "$directory/run" -output_overwrite true \
      -lattice_cells "$n,$n,$n" -lattice_spacing 0.001 -bc_z1_displacement "0,0,-$(echo "0.0001 * $n" | bc -l)" \
      -load_steps 10 "${options[@]}" > "$directory/log.txt" 2>&1 || true
    /usr/bin/python3 - "$directory/run/summary.json" "$n" "$solver" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
name = "mumps (default)" if sys.argv[3] == "default" else " ".join(sys.argv[3].split()[:4])
print("%6d %10d %-28s %8d %8d %8d %10.3f %s" % (s["cells"], s["particles"], name, s["solver"]["nonlinear_iterations"],
      s["solver"]["linear_iterations"], s["solver"]["rejected_steps"], s["loop_seconds"], s["status"][:40]))
PY
  done
done
rm -rf "$directory"
