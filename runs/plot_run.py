#!/usr/bin/python3
"""Draws a run directory to PNG: the deformed shape (last frame, coloured by V/V0) and the time
histories of volume, energy and face reaction forces (history.csv).

    /usr/bin/python3 runs/plot_run.py DIR [--face z1] [--output DIR/plots.png]

Needs a run with output_interval > 0 (frames and history.csv); uses Debian's matplotlib and h5py.
"""
import argparse
import csv
import glob
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("directory")
    parser.add_argument("--face", default=None, help="face whose reaction is plotted (default: the most loaded)")
    parser.add_argument("--output", default=None)
    arguments = parser.parse_args()
    directory = arguments.directory
    history_path = os.path.join(directory, "history.csv")
    frames = sorted(glob.glob(os.path.join(directory, "frames", "frame-*.h5")))
    if not os.path.exists(history_path) or not frames:
        sys.exit("plot_run.py: %s has no history.csv or frames: run mss with -output_interval > 0" % directory)
    with open(history_path) as f:
        rows = list(csv.DictReader(f))
    column = {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    faces = ["x0", "x1", "y0", "y1", "z0", "z1"]
    face = arguments.face or max(faces, key=lambda name: max(
        np.abs(column[name + "_reaction_" + axis]).max() for axis in "xyz"))

    with h5py.File(os.path.join(directory, "frames", "mesh.h5"), "r") as f:
        topology = f["topology"][...]
    with h5py.File(frames[-1], "r") as f:
        position = f["position"][...]
        volume_ratio = f["volume_ratio"][...]
    centres = position[topology].mean(axis=1)

    figure = plt.figure(figsize=(13, 8))
    shape = figure.add_subplot(2, 2, 1, projection="3d")
    points = shape.scatter(centres[:, 0], centres[:, 1], centres[:, 2], c=volume_ratio, cmap="coolwarm", s=12)
    figure.colorbar(points, ax=shape, shrink=0.6, label="V/V0")
    shape.set_title("deformed shape at t = %.4g s (cell centres)" % column["time"][-1])
    shape.set_xlabel("x (m)"), shape.set_ylabel("y (m)"), shape.set_zlabel("z (m)")
    ranges = np.ptp(position, axis=0)
    shape.set_box_aspect(np.maximum(ranges, 1e-3 * ranges.max()))

    axes = figure.add_subplot(2, 2, 2)
    axes.plot(column["time"], column["volume"] / summary["volume_initial"], marker=".")
    axes.set_xlabel("time (s) or load factor"), axes.set_ylabel("V / V_initial"), axes.set_title("volume")
    axes = figure.add_subplot(2, 2, 3)
    for key, label in (("energy_elastic", "elastic"), ("energy_kinetic", "kinetic"), ("energy_gravity", "gravity")):
        axes.plot(column["time"], column[key], marker=".", label=label)
    total = column["energy_elastic"] + column["energy_kinetic"] + column["energy_gravity"]
    axes.plot(column["time"], total, "k--", label="total")
    axes.set_xlabel("time (s) or load factor"), axes.set_ylabel("energy (J)"), axes.legend(), axes.set_title("energy")
    axes = figure.add_subplot(2, 2, 4)
    for axis in "xyz":
        axes.plot(column["time"], column["%s_reaction_%s" % (face, axis)], marker=".", label="R_" + axis)
    axes.set_xlabel("time (s) or load factor"), axes.set_ylabel("force (N)"), axes.legend()
    axes.set_title("reaction on face %s (%s)" % (face, summary["faces"][face]["condition"]))
    figure.suptitle("%s: %s, %d cells, %s" % (directory, summary["problem"], summary["cells"], summary["status"]))
    figure.tight_layout()
    output = arguments.output or os.path.join(directory, "plots.png")
    figure.savefig(output, dpi=90)
    print("plot_run.py: wrote %s" % output)


if __name__ == "__main__":
    main()
