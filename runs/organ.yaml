# A soft organ-like ellipsoid (12 x 9 x 7 cells of 5 mm) resting on a small bonded patch at the
# bottom of its bounding box, sagging under gravity; nearly incompressible soft tissue
# (E = 5 kPa, nu = 0.45), mass-damped so that it settles. Explicit velocity Verlet at the default
# step (half the estimated stable limit). Shows the masked-lattice path: only the cells inside
# the ellipsoid exist, and the volume is kept (summary.json volume_final / volume_initial).
problem: dynamic
lattice:
  cells: 12,9,7
  spacing: 0.005
  shape: ellipsoid
material:
  E: 5e3
  nu: 0.45
  density: 1050
gravity: 0,0,-9.81
bc:
  z0: fixed
damping_mass: 20
ts:
  type: basicsymplectic
  max_time: 0.3
output_dir: output/organ
