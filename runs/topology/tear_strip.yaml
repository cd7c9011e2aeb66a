# Tearing of a notched strip: a 24 x 1 x 12 strip of 2 mm cells (E = 20 kPa, nu = 0.3), its x0 end
# fixed and its x1 end a plate pulled by 12 mm over 1 s. The notch: the top three cells of column
# 11 (x from 22 to 24 mm) are removed at the start. A face separates where the
# mean axial strain of the two cells across it exceeds 0.12: the tear starts at the notch's root
# and runs down through the strip.
#   mpirun -n 2 build/mss run runs/topology/tear_strip.yaml -output_dir tear_strip
lattice: {cells: "24,1,12", spacing: 0.002}
material: {E: 20000, nu: 0.3, density: 1000, tear_strain: 0.12}
bc:
  x0: fixed
  x1: plate
  x1_displacement: 0.012,0,0
  x1_ramp: 1.0
damping_mass: 50
removes: notch
remove:
  notch:
    time: 0
    shape: box
    half_extents: 0.0009,0.0009,0.0029
    position: 0.023,0.001,0.021
ts_max_time: 1.2
output_interval: 0.02
