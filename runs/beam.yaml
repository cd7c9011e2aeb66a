# The paper's experiment 2: a cantilever beam under gravity, E = 400 kPa, nu = 0.3,
# rho = 1000 kg/m^3; 10 x 2 x 2 cm (the CalculiX peer's geometry), clamped at x = 0. Static
# equilibrium over 5 load steps. Shows a smooth bending line (summary.json: faces.x1 mean
# displacement is the tip deflection); the classical MSS (-material_volume_correction false
# -material_calibration paper) is the one that wrinkles at the bottom.
problem: static
lattice:
  cells: 20,4,4
  spacing: 0.005
material:
  E: 400e3
  nu: 0.3
  density: 1000
gravity: 0,0,-9.81
bc:
  x0: fixed
load_steps: 5
output_dir: output/beam
