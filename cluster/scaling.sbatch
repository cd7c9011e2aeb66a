#!/bin/bash
# Strong and weak scaling of explicit steps on a Slurm cluster; one CSV row per run.
#   sbatch -n 64 cluster/scaling.sbatch [CELLS_PER_RANK_EDGE] [STEPS]
# For every power of two of ranks up to SLURM_NTASKS: strong scaling runs one fixed lattice of
# edge x edge x (edge * SLURM_NTASKS) cells; weak scaling keeps edge^3 cells per rank. Results: $MSS_RESULTS (default
# results/scaling-<jobid>.csv) with ranks, kind, cells, particles, steps, loop_seconds and
# ns_per_particle_step.
#SBATCH --job-name=mss-scaling
#SBATCH --output=mss-scaling-%j.out
set -euo pipefail
edge=${1:-40}
steps=${2:-100}
mss=${MSS:-build/mss}
scene=${MSS_SCENE:-runs/benchmarks/explicit_step.yaml}
results=${MSS_RESULTS:-results/scaling-${SLURM_JOB_ID:-local}.csv}
launcher=${MSS_LAUNCHER:-mpirun}
mkdir -p "$(dirname "$results")"
[ -f "$results" ] || echo "ranks,kind,cells,particles,steps,loop_seconds,ns_per_particle_step" > "$results"
total=${SLURM_NTASKS:-1}
run() { # ranks kind nx ny nz
  local directory
  directory=$(mktemp -d "${TMPDIR:-/tmp}/mss-scaling.XXXXXX")
  $launcher -n "$1" "$mss" run "$scene" -lattice_cells "$3,$4,$5" -ts_max_steps "$steps" \
    -output_dir "$directory" -output_overwrite true -progress_interval 0 > "$directory/log.txt"
  /usr/bin/python3 - "$directory/summary.json" "$1" "$2" >> "$results" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("%s,%s,%d,%d,%d,%.6f,%.3f" % (sys.argv[2], sys.argv[3], s["cells"], s["particles"], s["steps"],
      s["loop_seconds"], s["loop_seconds"] / max(s["steps"], 1) / s["particles"] * 1e9))
PY
  rm -rf "$directory"
}
ranks=1
while [ "$ranks" -le "$total" ]; do
  run "$ranks" strong "$edge" "$edge" "$((edge * total))"
  run "$ranks" weak "$edge" "$edge" "$((edge * ranks))"
  ranks=$((ranks * 2))
done
echo "mss scaling: results in $results"
