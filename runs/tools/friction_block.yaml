# A block on a plane tool (mu = 0.5), its top face a plate pressed down 1 mm and moved sideways
# by bc_z1_displacement dx,0,-0.001: it sticks while the tangential force stays below mu N and
# slides at mu N beyond.
lattice: {cells: "4,4,2", spacing: 0.01}
material: {E: 20000, nu: 0.3, density: 1000}
bc:
  z1: plate
  z1_displacement: 0.003,0,-0.001
problem: static
load_steps: 10
tools: floor
tool:
  floor:
    shape: plane
    normal: 0,0,1
    position: 0,0,0
    friction: 0.5
