# Simple shear of a block bonded between two plates: z0 fixed, the z1 plate moved by 5 % of
# the height along x. The reaction on z1 over its area, divided by the shear strain, is close
# to the shear modulus mu = E / (2 (1 + nu)) (the free x and y faces make it slightly softer).
problem: static
lattice:
  cells: 8,8,4
  spacing: 0.0025
material:
  E: 20e3
  nu: 0.49
bc:
  z0: fixed
  z1: plate
  z1_displacement: 5e-4,0,0
load_steps: 4
output_dir: output/shear
