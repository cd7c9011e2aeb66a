# The cut bar (runs/topology/cut_bar.yaml) with a pushing tool: a capsule with friction (radius
# 4 mm, centred 3 mm left of the cut plane x = 30 mm) presses 1 mm into the top of the bar before
# the blade cuts and holds there. The cut changes the contact surface under the probe: applied in
# place, the surface is found anew, the friction histories kept, each new particle taking its
# parent's.
lattice: {cells: "12,4,4", spacing: 0.005}
material: {E: 20000, nu: 0.3, density: 1000}
bc:
  x0: fixed
  x1: plate
  x1_displacement: 0.003,0,0
  x1_ramp: 0.05
damping_mass: 20
tools: blade,probe
tool:
  blade:
    shape: capsule
    radius: 0.0005
    length: 0.03
    axis: 0,1,0
    path: "0,0.03125,0.01,0.025; 0.1,0.03125,0.01,0.025; 0.15,0.03125,0.01,-0.005; 0.3,0.03125,0.01,-0.005"
    cuts: true
  probe:
    shape: capsule
    radius: 0.004
    length: 0.03
    axis: 0,1,0
    path: "0,0.028,0.01,0.0245; 0.05,0.028,0.01,0.023; 0.3,0.028,0.01,0.023"
    friction: 0.5
ts_type: verlet
ts_max_time: 0.2
output_interval: 0.01
