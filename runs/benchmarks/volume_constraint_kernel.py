#!/usr/bin/python3
"""Is the kernel of the per-cell volume constraint spanned by local functions?

B is the linearized volume constraint of the hybrid model at rest (one row per cell, dV_c/dx: the
Q1-P0 divergence). A block (Schwarz) smoother for A + k B^T B is robust in k only if ker B is the
sum of its intersections with the smoother's patches (Lee, Wu, Xu, Zikatanov 2007). This script
builds B on an n^3 box with every boundary particle fixed, computes dim ker B, the number of
spurious pressure modes (cells - rank B), and the dimension spanned by the kernels of B restricted
to patches: the 8 corners of one cell, and the 27 and 125 particles around one particle.
Asserts nothing.

    /usr/bin/python3 runs/benchmarks/volume_constraint_kernel.py [n]
"""
import itertools
import sys

import numpy as np


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    if n < 2:
        sys.exit("volume_constraint_kernel: n must be at least 2")
    N = n + 1

    def particle(i, j, k):
        return i + N * (j + N * k)

    rows = []
    for k, j, i in itertools.product(range(n), repeat=3):
        row = np.zeros(3 * N ** 3)
        for a in range(8):
            offset = (a & 1, (a >> 1) & 1, (a >> 2) & 1)
            p = particle(i + offset[0], j + offset[1], k + offset[2])
            for d in range(3):
                row[3 * p + d] += (1 if offset[d] else -1) / 4.0  # dV/dx of the unit cell
        rows.append(row)
    B = np.array(rows)
    free = [3 * particle(i, j, k) + d for k, j, i in itertools.product(range(N), repeat=3)
            if 0 < i < n and 0 < j < n and 0 < k < n for d in range(3)]
    column = {f: m for m, f in enumerate(free)}
    Bf = B[:, free]
    rank = np.linalg.matrix_rank(Bf, 1e-10)
    kernel = len(free) - rank
    print("n = %d: %d free coordinates, %d cells, rank B = %d, dim ker B = %d, spurious pressure modes = %d"
          % (n, len(free), n ** 3, rank, kernel, n ** 3 - rank))

    def local_span(patches):
        vectors = []
        for patch in patches:
            local = [column[3 * p + d] for p in patch for d in range(3) if 3 * p + d in column]
            if not local:
                continue
            _, values, right = np.linalg.svd(Bf[:, local])
            for v in right[(values > 1e-10).sum():]:
                full = np.zeros(len(free))
                full[local] = v
                vectors.append(full)
        return len(vectors), (np.linalg.matrix_rank(np.array(vectors), 1e-8) if vectors else 0)

    cells = [[particle(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1)) for a in range(8)]
             for k, j, i in itertools.product(range(n), repeat=3)]
    count, span = local_span(cells)
    print("  patches of one cell's 8 corners: %d local kernel vectors spanning %d of %d" % (count, span, kernel))
    for radius in (1, 2):
        stars = [[particle(i + a, j + b, k + c) for c, b, a in itertools.product(range(-radius, radius + 1), repeat=3)
                  if 0 <= i + a <= n and 0 <= j + b <= n and 0 <= k + c <= n]
                 for k, j, i in itertools.product(range(N), repeat=3)]
        count, span = local_span(stars)
        print("  patches of the %d particles around one: %d local kernel vectors spanning %d of %d"
              % ((2 * radius + 1) ** 3, count, span, kernel))


if __name__ == "__main__":
    main()
