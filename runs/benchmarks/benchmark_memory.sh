#!/usr/bin/env bash
# Peak resident memory per particle of explicit (velocity Verlet) and implicit (generalized-alpha:
# MUMPS, CG + GAMG, CG + the cell multigrid) runs, one rank: the difference in peak RSS between two lattice sizes divided by the
# difference in particles (so fixed costs, MPI and PETSc libraries, drop out).
#   bash runs/benchmarks/benchmark_memory.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DMSS_NATIVE=ON -DMSS_TESTS=OFF -DMSS_BENCHMARKS=ON > /dev/null
cmake --build build-native -j "$(nproc)" > /dev/null
directory=$(mktemp -d /tmp/mss-memory-benchmark.XXXXXX)
peak() { # cells options... -> kB
  /usr/bin/time -f "%M" -o "$directory/rss" build-native/mss run runs/benchmarks/explicit_step.yaml \
    -lattice_cells "$1" -output_dir "$directory/run" -output_overwrite true "${@:2}" > /dev/null
  cat "$directory/rss"
}
report() { # label small large options...
  local small large
  small=$(peak "$2" "${@:4}")
  large=$(peak "$3" "${@:4}")
  /usr/bin/python3 -c "
def particles(c): return (c[0] + 1) * (c[1] + 1) * (c[2] + 1)
a, b = [int(x) for x in '$2'.split(',')], [int(x) for x in '$3'.split(',')]
print('%-34s %8.0f bytes per particle (peak %d kB at %d particles, %d kB at %d)' % ('$1',
      ($large - $small) * 1024.0 / (particles(b) - particles(a)), $small, particles(a), $large, particles(b)))"
}
report "explicit (velocity Verlet)" 49,49,49 99,99,99 -ts_max_steps 5
report "implicit (alpha2, MUMPS LU)" 11,11,11 19,19,19 -ts_type alpha2 -ts_dt 1e-4 -ts_max_steps 2
report "implicit (alpha2, CG + GAMG)" 23,23,23 39,39,39 -ts_type alpha2 -ts_dt 1e-4 -ts_max_steps 2 \
  -linear_solver gamg
report "implicit (alpha2, CG + cell multigrid)" 23,23,23 39,39,39 -ts_type alpha2 -ts_dt 1e-4 -ts_max_steps 2 \
  -linear_solver cell_multigrid
rm -rf "$directory"
