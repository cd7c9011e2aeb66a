# A resection that unbalances the ranks: the quarter x, y < 25 mm of a 10 x 10 x 8 block of 5 mm
# cells is removed at t = 0.1 s, so that at 2 ranks (METIS cuts the block across x or y) one rank
# loses half its cells and the lattice is partitioned anew.
lattice: {cells: "10,10,8", spacing: 0.005}
material: {E: 20000, nu: 0.45, density: 1000}
gravity: 0,0,-9.81
bc: {z0: fixed}
damping_mass: 60
removes: quarter
remove:
  quarter:
    time: 0.1
    shape: box
    half_extents: 0.0125,0.0125,0.05
    position: 0.0125,0.0125,0.02
ts_max_time: 0.3
