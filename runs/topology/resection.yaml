# Resection of a sphere from a block under gravity: a 10 x 10 x 8 block of 5 mm cells (E = 20 kPa,
# nu = 0.45) rests on its fixed base z0 and settles under gravity; at t = 0.3 s the cells whose
# centre lies within 12 mm of (25, 25, 30) mm are removed (a pocket in the top) and the rest
# settles again: the base reaction falls by the weight of the removed cells.
#   mpirun -n 2 build/mss run runs/topology/resection.yaml -output_dir resection
lattice: {cells: "10,10,8", spacing: 0.005}
material: {E: 20000, nu: 0.45, density: 1000}
gravity: 0,0,-9.81
bc: {z0: fixed}
damping_mass: 60
removes: pocket
remove:
  pocket:
    time: 0.3
    shape: sphere
    radius: 0.012
    position: 0.025,0.025,0.03
ts_max_time: 0.6
output_interval: 0.01
