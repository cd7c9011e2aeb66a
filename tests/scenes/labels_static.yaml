# Static counterpart of labels_block.yaml: the three-label cantilever's equilibrium under gravity.
problem: static
load_steps: 2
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
progress_interval: 0
