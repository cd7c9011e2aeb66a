# The resection of runs/topology/resection.yaml as a static problem: gravity applied over 4 load
# steps on the block (fixed base z0); after the load step that reaches half the load the pocket's
# cells are removed and the equilibrium is solved again at that load, then the load goes on to 1.
# The base reaction at full load is the weight of the cells left.
#   mpirun -n 2 build/mss run runs/topology/resection_static.yaml -output_dir resection_static
problem: static
load_steps: 4
lattice: {cells: "10,10,8", spacing: 0.005}
material: {E: 20000, nu: 0.45, density: 1000}
gravity: 0,0,-9.81
bc: {z0: fixed}
removes: pocket
remove:
  pocket:
    time: 0.5
    shape: sphere
    radius: 0.012
    position: 0.025,0.025,0.03
output_interval: 1
