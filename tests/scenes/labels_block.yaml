# Test scene for labels: a damped cantilever of three materials (the label map is written by
# tests/label_check.py: layers of labels 1 and 3 along x, a block of label 7 inside), sagging
# under gravity. Labels differ in E, nu and density; every kappa > 0 so that implicit_volume applies.
lattice:
  spacing: 0.01
material:
  E: 20e3
  nu: 0.45
  label:
    1:
      nu: 0.3
    3:
      E: 60e3
      density: 1500
    7:
      E: 200e3
      nu: 0.49
      density: 1200
gravity: 0,0,-9.81
bc:
  x0: fixed
damping_mass: 5
ts:
  max_time: 0.1
checkpoint_interval: 0.05
checkpoint_keep: 10
progress_interval: 0
