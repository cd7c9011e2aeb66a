# Benchmark scene: about a million particles (100^3 cells), explicit, a checkpoint after every
# step; used by benchmark_checkpoint.sh.
lattice:
  cells: 100,100,100
  spacing: 0.001
material:
  E: 20e3
  nu: 0.4999
bc:
  z0: fixed
gravity: 0,0,-9.81
ts:
  type: verlet # explicit, as said (the default here is implicit_volume)
  max_steps: 6
checkpoint_interval: 1e-12
checkpoint_keep: 1
progress_interval: 0
