# Benchmark scene: 216^3 = 10,077,696 cells (10.2 million particles), one explicit step;
# used by benchmark_setup.sh to time lattice generation, METIS partition and ghost set-up.
lattice:
  cells: 216,216,216
  spacing: 0.001
material:
  E: 20e3
  nu: 0.4999
ts:
  type: verlet # the explicit step (the default here, implicit_volume, would set up its pressure solver)
  max_steps: 1
progress_interval: 0
