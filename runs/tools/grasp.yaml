# Grasp and pull: a soft ellipsoid rests on a frictionless floor; two capsules close on it from
# the sides, lift it 3 cm against gravity and hold it. With tool_left_friction and
# tool_right_friction 0.5 it is held; at 0.05 it slips out and falls back.
#   mpirun -n 2 build/mss run runs/tools/grasp.yaml -output_dir grasp
lattice: {cells: "8,6,6", spacing: 0.01, shape: ellipsoid}
material: {E: 20000, nu: 0.45, density: 1000}
gravity: 0,0,-9.81
damping_mass: 5
tools: floor,left,right
tool:
  floor:
    shape: plane
    normal: 0,0,1
    position: 0,0,0
  left:
    shape: capsule
    radius: 0.01
    length: 0.08
    axis: 0,1,0
    path: "0,-0.0101,0.03,0.03;0.2,-0.0021,0.03,0.03;0.5,-0.0021,0.03,0.06;0.8,-0.0021,0.03,0.06"
    friction: 0.5
  right:
    shape: capsule
    radius: 0.01
    length: 0.08
    axis: 0,1,0
    path: "0,0.0901,0.03,0.03;0.2,0.0821,0.03,0.03;0.5,0.0821,0.03,0.06;0.8,0.0821,0.03,0.06"
    friction: 0.5
ts_max_time: 0.8
output_interval: 0.02
