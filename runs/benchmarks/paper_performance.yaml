# The paper's performance experiment: 10 s of simulated time on a 1,000-cell sample (10 x 10 x 10
# unit cubes). Loading (the paper does not give it): the bonded 10 % compression of
# runs/compression.yaml, ramped over the first second, then held; mild mass damping. E = 20 kPa and
# nu = 0.4999 here; benchmark_paper_performance.sh also runs E = 400 kPa, nu = 0.3. Default
# integrator and step (velocity Verlet at half the estimated stable step).
lattice:
  cells: 10,10,10
  spacing: 1.0
material:
  E: 20e3
  nu: 0.4999
  density: 1000
bc:
  z0: fixed
  z1: plate
  z1_displacement: 0,0,-1.0
  z1_ramp: 1.0
damping_mass: 2
ts:
  max_time: 10
progress_interval: 0
