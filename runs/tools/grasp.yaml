# Grasp and pull: a soft ellipsoid (6 x 6 x 10 cm, E = 20 kPa, nu = 0.45) rests on a frictionless
# floor; two capsules close on it from the sides in 0.3 s, lift it 3 cm in 0.4 s against gravity
# and hold it. At friction 0.5 (the default here) it is held off the floor; at 0.05 it slips out
# and falls back:
#   mpirun -n 2 build/mss run runs/tools/grasp.yaml -output_dir grasp
#   mpirun -n 2 build/mss run runs/tools/grasp.yaml -output_dir grasp-slip \
#       -tool_left_friction 0.05 -tool_right_friction 0.05
lattice: {cells: "12,12,20", spacing: 0.005, shape: ellipsoid}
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
    path: "0,-0.0101,0.03,0.05;0.3,-0.0005,0.03,0.05;0.7,-0.0005,0.03,0.08;1.0,-0.0005,0.03,0.08"
    friction: 0.5
  right:
    shape: capsule
    radius: 0.01
    length: 0.08
    axis: 0,1,0
    path: "0,0.0701,0.03,0.05;0.3,0.0605,0.03,0.05;0.7,0.0605,0.03,0.08;1.0,0.0605,0.03,0.08"
    friction: 0.5
ts_max_time: 1.0
output_interval: 0.02
