# Uniaxial tension of a block: rollers on x0, y0, z0 and a slip plate on z1 pulled by 1 % of the
# height. Uniaxial stress is an exact affine state of the lattice, so the reaction on z1 divided
# by the area and the strain returns E, and -(x1 mean displacement / width) / strain returns nu.
problem: static
lattice:
  cells: 6,6,10
  spacing: 0.001
material:
  E: 50e3
  nu: 0.45
bc:
  x0: roller
  y0: roller
  z0: roller
  z1: roller
  z1_displacement: 0,0,1e-4
load_steps: 2
output_dir: output/tension
