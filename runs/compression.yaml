# The paper's experiment 1: 10 % bonded compression of a 5x5x5 sample of unit cubes,
# E = 20 kPa, nu = 0.4999 (nearly incompressible). The bottom plate is fixed, the top plate is
# moved down by 0.5 (10 % of the height) over 10 load steps. Shows that the hybrid model keeps
# the volume: summary.json volume_final stays near 125; with -material_volume_correction false
# (the classical MSS) the volume drops (the paper reports 115.196 classical, 124.959 hybrid).
problem: static
lattice:
  cells: 5,5,5
  spacing: 1.0
material:
  E: 20e3
  nu: 0.4999
  density: 1000
bc:
  z0: fixed
  z1: plate
  z1_displacement: 0,0,-0.5
load_steps: 10
output_dir: output/compression
