# Benchmark scene: 39^3 cells = 64,000 particles (the LAMMPS peer's lattice), nearly
# incompressible (nu = 0.4999, volume correction on), explicit velocity Verlet (mss's fused
# verlet TS type, the default), 1000 steps.
lattice:
  cells: 39,39,39
  spacing: 0.001
material:
  E: 20e3
  nu: 0.4999
initial_velocity: 0,0,0.001
ts:
  type: verlet
  max_steps: 1000
progress_interval: 0
