#!/usr/bin/python3
"""The slowest modes of the cell multigrid: eigenpairs of M^-1 J on a small lattice.

Reads what `build-native/mss-pressure-schur-study -n N -two_level -dump_dense FILE [...]` wrote
(one rank) and prints the smallest eigenvalues of the preconditioned operator (free coordinates
only), and for each of the slowest modes how oscillatory it is (mean squared difference between
neighbouring particles over the mean square, ~0 for smooth fields, ~2-4 for alternating ones) and
|B v| / |v| (0: volume-preserving). With the cell patches alone the slowest modes at nu = 0.4999
alternate along lattice lines (u_z = (-1)^i g(j, k)); with the line patches they are smooth
volume-preserving fields, which the harmonic cell-centre rows of the interpolation then fix.

    /usr/bin/python3 runs/benchmarks/preconditioned_modes.py FILE N [MODES]
"""
import sys

import numpy as np


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit("usage: preconditioned_modes.py FILE N [MODES]")
    path, n = sys.argv[1], int(sys.argv[2])
    modes = int(sys.argv[3]) if len(sys.argv) == 4 else 12
    size, cells = 3 * (n + 1) ** 3, n ** 3
    data = np.fromfile(path)
    if data.size != 2 * size * size + size * cells + 4 * (n + 1) ** 3:
        sys.exit("%s: not a -dump_dense file of an %d^3 box" % (path, n))
    jacobian = data[:size * size].reshape(size, size).T
    preconditioner = data[size * size:2 * size * size].reshape(size, size).T
    gradient = data[2 * size * size:2 * size * size + size * cells].reshape(size, cells).T
    particles = data[2 * size * size + size * cells:].reshape(-1, 4).astype(int)
    free = np.where(np.abs(np.diag(preconditioner)) > 0)[0]
    values, vectors = np.linalg.eig((preconditioner @ jacobian)[np.ix_(free, free)])
    order = np.argsort(values.real)
    print("smallest eigenvalues of M^-1 J: %s" % " ".join("%.4f" % v for v in values.real[order[:modes]]))
    print("largest: %.4f" % values.real[order[-1]])
    for m in range(modes):
        vector = np.zeros(size)
        vector[free] = vectors[:, order[m]].real
        field = np.zeros((n + 1, n + 1, n + 1, 3))
        for block, i, j, k in particles:
            field[i, j, k] = vector[3 * block:3 * block + 3]
        roughness = sum(np.sum(np.diff(field, axis=a) ** 2) for a in range(3)) / (3 * np.sum(field ** 2))
        print("mode %2d: eigenvalue %.4f, neighbour difference / value %.2f, |B v| / |v| %.1e" %
              (m, values.real[order[m]], roughness, np.linalg.norm(gradient @ vector) / np.linalg.norm(vector)))


if __name__ == "__main__":
    main()
