# Test scene for checkpoint and restart: a damped cantilever block sagging under gravity.
lattice:
  cells: 6,4,4
  spacing: 0.01
material:
  E: 20e3
  nu: 0.45
gravity: 0,0,-9.81
bc:
  x0: fixed
damping_mass: 5
ts:
  max_time: 0.2
checkpoint_interval: 0.05
checkpoint_keep: 10
progress_interval: 0
