# The notched strip of runs/topology/tear_strip.yaml torn quasi-statically: x1 pulled by 6 mm over
# 30 load steps; after each converged load step the faces above the tear strain separate and the
# equilibrium is solved again at that load, until no face tears; then the load goes on. The notch
# is removed after the first load step.
#   mpirun -n 2 build/mss run runs/topology/tear_strip_static.yaml -output_dir tear_strip_static
problem: static
load_steps: 30
lattice: {cells: "24,1,12", spacing: 0.002}
material: {E: 20000, nu: 0.3, density: 1000, tear_strain: 0.12}
bc:
  x0: fixed
  x1: plate
  x1_displacement: 0.006,0,0
removes: notch
remove:
  notch:
    time: 0
    shape: box
    half_extents: 0.0009,0.0009,0.0029
    position: 0.023,0.001,0.021
output_interval: 1
