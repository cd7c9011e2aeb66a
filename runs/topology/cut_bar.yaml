# A bar under tension cut through its whole cross-section: a 12 x 4 x 4 bar of 5 mm cells
# (E = 20 kPa, nu = 0.3), x0 fixed, x1 a plate pulled by 3 mm (5 %) over 0.05 s and held. At
# t = 0.1 s a blade (a capsule's axis segment across y) sweeps down through the bar at x = 31 mm
# in 0.05 s: the faces between cells 5 and 6 along x separate, the reaction on x1 falls to zero
# and the halves part:
#   mpirun -n 2 build/mss run runs/topology/cut_bar.yaml -output_dir cut_bar
lattice: {cells: "12,4,4", spacing: 0.005}
material: {E: 20000, nu: 0.3, density: 1000}
bc:
  x0: fixed
  x1: plate
  x1_displacement: 0.003,0,0
  x1_ramp: 0.05
damping_mass: 20
tools: blade
tool:
  blade:
    shape: capsule
    radius: 0.0005
    length: 0.03
    axis: 0,1,0
    path: "0,0.03125,0.01,0.025; 0.1,0.03125,0.01,0.025; 0.15,0.03125,0.01,-0.005; 0.3,0.03125,0.01,-0.005"
    cuts: true
ts_type: verlet
ts_max_time: 0.3
output_interval: 0.01
