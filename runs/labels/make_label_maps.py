#!/usr/bin/python3
"""Writes the label maps of the heterogeneous validation scenes as HDF5 files (dataset "labels",
uint8, shape (nx, ny, nz)), for lattice_labels.

    /usr/bin/python3 runs/labels/make_label_maps.py layered OUT.h5 --cells 4,4,8
    /usr/bin/python3 runs/labels/make_label_maps.py inclusion OUT.h5 --cells 8,8,8 [--radius 0.25]

layered: a column whose lower half in z is label 1 and upper half label 2.
inclusion: a block of label 1 with a sphere of label 2 at its centre, of radius `radius` times the
block's smallest edge, made of the cells whose centres lie inside it.
"""
import argparse

import h5py
import numpy as np


def layered(cells):
    labels = np.ones(cells, dtype=np.uint8)
    labels[:, :, cells[2] // 2:] = 2
    return labels


def inclusion(cells, radius):
    centres = [(np.arange(n) + 0.5) for n in cells]
    x, y, z = np.meshgrid(*centres, indexing="ij")
    r = radius * min(cells)
    inside = (x - cells[0] / 2) ** 2 + (y - cells[1] / 2) ** 2 + (z - cells[2] / 2) ** 2 <= r * r
    labels = np.ones(cells, dtype=np.uint8)
    labels[inside] = 2
    return labels


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kind", choices=["layered", "inclusion"])
    parser.add_argument("out")
    parser.add_argument("--cells", default="4,4,8", help="nx,ny,nz")
    parser.add_argument("--radius", type=float, default=0.25, help="inclusion radius / smallest edge")
    args = parser.parse_args()
    cells = tuple(int(n) for n in args.cells.split(","))
    labels = layered(cells) if args.kind == "layered" else inclusion(cells, args.radius)
    with h5py.File(args.out, "w") as f:
        f.create_dataset("labels", data=labels)
    print("%s: %s cells, label 2 in %d" % (args.out, "x".join(map(str, cells)), int((labels == 2).sum())))


if __name__ == "__main__":
    main()
