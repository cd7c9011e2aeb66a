# A tissue sample of 1,000 cells: 10 x 10 x 10 cells of 1 cm (a 10 cm block), E = 20 kPa,
# nu = 0.4999, rho = 1000 kg/m^3, resting on its base (z0 fixed) under gravity, mass damping
# 5 1/s, 10 s of simulated time with the default integrator. benchmark_tissue_realtime.sh runs it
# at 1 and 2 ranks for several materials and integrators against a converged reference.
lattice:
  cells: 10,10,10
  spacing: 0.01
material:
  E: 20e3
  nu: 0.4999
  density: 1000
gravity: 0,0,-9.81
bc:
  z0: fixed
damping_mass: 5
ts:
  max_time: 10
progress_interval: 0
