# A live incision: a blade (a capsule's axis segment, 4 cm along z) whose target positions come
# from a client on a Unix socket at 1 kHz; runs/tools/tool_client.py presses it 2 cm into the top
# of the 1,000-cell tissue sample and drives it along a circle, cutting a circular incision:
#   runs/tools/tool_client.py --socket /tmp/mss-blade.sock --start 0.05,0.05,0.12 --radius 0.02 \
#       --depth 0.02 --descent 0.05 --period 0.2 --output blade.csv &
#   mpirun -n 2 build/mss run runs/topology/live_incision.yaml
lattice: {cells: "10,10,10", spacing: 0.01}
material: {E: 20000, nu: 0.4999, density: 1000}
bc: {z0: fixed}
damping_mass: 20
tools: blade
tool:
  blade:
    shape: capsule
    radius: 0.001
    length: 0.04
    axis: 0,0,1
    position: 0.05,0.05,0.12
    input: /tmp/mss-blade.sock
    input_rate: 1000
    cuts: true
ts_max_time: 0.25
output_interval: 0.01
