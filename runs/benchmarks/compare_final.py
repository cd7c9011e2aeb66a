#!/usr/bin/python3
"""The difference of two runs' final states: max |x_a - x_b| over the particles, and that divided by
the largest displacement of run b (from the rest lattice of a box of CELLS cells of SPACING).

    /usr/bin/python3 runs/benchmarks/compare_final.py DIR_A DIR_B CELLS SPACING
    e.g. ... output/a output/b 10,10,10 0.01
"""
import os
import sys

import h5py
import numpy as np


def final(directory):
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        order = np.argsort(f["particle_id"][...])
        return f["particle_id"][...][order], f["position"][...][order]


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    _, a = final(sys.argv[1])
    ids, b = final(sys.argv[2])
    nx, ny, _ = (int(c) + 1 for c in sys.argv[3].split(","))
    rest = float(sys.argv[4]) * np.stack([ids % nx, (ids // nx) % ny, ids // (nx * ny)], axis=1)
    difference = np.abs(a - b).max()
    print("max |x_a - x_b| = %.3e m, relative to the largest displacement of b: %.3e" %
          (difference, difference / np.abs(b - rest).max()))


if __name__ == "__main__":
    main()
