# A capsule with friction dragged across the tissue sample along a path (dynamic), checkpointed.
lattice: {cells: "8,8,4", spacing: 0.01}
material: {E: 20000, nu: 0.45, density: 1000}
bc: {z0: fixed}
damping_mass: 10
tools: probe
tool:
  probe:
    shape: capsule
    radius: 0.01
    length: 0.04
    axis: 0,1,0
    path: "0,0.02,0.04,0.0501;0.05,0.02,0.04,0.045;0.2,0.06,0.04,0.045"
    friction: 0.4
ts_max_time: 0.2
