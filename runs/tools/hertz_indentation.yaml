# A rigid sphere pressed into a block (quarter model: rollers on x0 and y0, the sphere centred on
# the x = y = 0 edge), frictionless, static load steps; Hertz: F = 4/3 E/(1 - nu^2) R^1/2 d^3/2,
# four times the tool force of this quarter.
lattice: {cells: "12,12,8", spacing: 0.001}
material: {E: 10000, nu: 0.3, density: 1000}
bc: {x0: roller, y0: roller, z0: fixed}
problem: static
load_steps: 4
tools: probe
tool:
  probe:
    shape: sphere
    radius: 0.006
    position: 0,0,0.014
    displacement: 0,0,-0.0008
output_interval: 1
