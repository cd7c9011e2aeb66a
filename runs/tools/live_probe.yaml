# The live loop on the 1,000-cell tissue sample: a probe whose target positions come from a
# client on a Unix socket at 1 kHz (runs/tools/tool_client.py drives it along a circle).
lattice: {cells: "10,10,10", spacing: 0.01}
material: {E: 20000, nu: 0.4999, density: 1000}
bc: {z0: fixed}
damping_mass: 20
tools: probe
tool:
  probe:
    shape: sphere
    radius: 0.02
    position: 0.05,0.05,0.1201
    input: /tmp/mss-probe.sock
    input_rate: 1000
ts_max_time: 0.3
