#!/usr/bin/python3
"""The paper's Fig. 2 as numbers and pictures.

(1-2) 10 % bonded compression of the 5x5x5 sample, E = 20 kPa, nu = 0.4999 (runs/compression.yaml),
      static: the final volume of the classical MSS and of the hybrid MSS (the paper: 115.196 and
      124.959 out of 125), with the paper's printed calibration beside the consistent one, and
      the classical lattice with and without face diagonals (the paper's classical MSS has
      edges and inner diagonals only).
(3-4) The cantilever under gravity, E = 400 kPa, nu = 0.3 (runs/beam.yaml), settled by a damped
      explicit run (a static Newton solve stays on the symmetric branch and would hide an
      instability), at the paper's 1 g and at 10 g: the bottom surface's wrinkle measure, the
      largest |second difference| of the bottom line's z across particles, less the same of the
      hybrid beam (bending curvature alone), in units of the lattice spacing.

Writes <out>/paper_figures.csv, compression.png and beam.png, and prints a Markdown table.

    /usr/bin/python3 runs/validation/paper_figures.py build/mss [--out output/paper_figures]
"""
import csv
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from mss_tools import cases  # noqa: E402

RUNS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

MODELS = [
    ("hybrid (consistent)", []),
    ("hybrid (paper calibration)", ["-material_calibration", "paper"]),
    ("classical, all springs", ["-material_volume_correction", "false"]),
    ("classical, no face diagonals", ["-material_volume_correction", "false", "-material_face_diagonals", "false"]),
]


def run(mss, scene, directory, options):
    result, _ = cases.launch(mss, [os.path.join(RUNS, scene)] + options, directory)
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        ids, position = f["particle_id"][:], f["position"][:]
    return result.returncode, summary, ids, position


def lattice_index(ids, cells):
    nx, ny = cells[0] + 1, cells[1] + 1
    return np.stack([ids % nx, (ids // nx) % ny, ids // (nx * ny)], axis=1)


def draw_face(axis, index, position, j, cells, color):
    """Lattice lines of the face y-index j, in the x-z plane."""
    grid = np.full((cells[0] + 1, cells[2] + 1, 2), np.nan)
    on = index[:, 1] == j
    grid[index[on, 0], index[on, 2]] = position[on][:, [0, 2]]
    for i in range(grid.shape[0]):
        axis.plot(grid[i, :, 0], grid[i, :, 1], color=color, lw=0.8)
    for k in range(grid.shape[1]):
        axis.plot(grid[:, k, 0], grid[:, k, 1], color=color, lw=0.8)


def wrinkle(index, position, cells, spacing):
    """Largest |second difference| of z along the bottom line at mid-width, over spacing."""
    line = (index[:, 2] == 0) & (index[:, 1] == cells[1] // 2)
    z = position[line][np.argsort(index[line, 0]), 2]
    return float(np.abs(np.diff(z, 2)).max() / spacing)


def main():
    parser = cases.study_parser(__doc__, "output/paper_figures")
    arguments = parser.parse_args()
    os.makedirs(arguments.out, exist_ok=True)
    rows = []

    figure, axes = plt.subplots(1, len(MODELS), figsize=(4 * len(MODELS), 4))
    for axis, (name, options) in zip(axes, MODELS):
        code, summary, ids, position = run(arguments.mss, "compression.yaml",
                                           os.path.join(arguments.out, "compression"), options)
        cells = [5, 5, 5]
        draw_face(axis, lattice_index(ids, cells), position, 0, cells, "C0")
        volume = summary["volume_final"]
        rows.append(dict(figure="compression 10 %, nu = 0.4999", model=name, status=summary["status"],
                         volume=volume, minimum_volume_ratio=summary["minimum_volume_ratio"], wrinkle=""))
        axis.set_title("%s\nV = %.3f of 125" % (name, volume), fontsize=9)
        axis.set_aspect("equal")
        axis.set_xlim(-1, 6)
        axis.set_ylim(-0.5, 5.5)
    figure.suptitle("10 % bonded compression, E = 20 kPa, nu = 0.4999, face y = 0 (paper: 115.196 / 124.959)")
    figure.tight_layout()
    figure.savefig(os.path.join(arguments.out, "compression.png"), dpi=110)

    beam_models = [MODELS[0], MODELS[2], MODELS[3]]
    figure, axes = plt.subplots(2, 1, figsize=(9, 7))
    cells, spacing = [20, 4, 4], 0.005
    for axis, g in zip(axes, (1, 10)):
        reference = None
        for color, (name, options) in zip(("C0", "C1", "C3"), beam_models):
            code, summary, ids, position = run(
                arguments.mss, "beam.yaml", os.path.join(arguments.out, "beam"),
                options + ["-gravity", "0,0,%r" % (-9.81 * g), "-problem", "dynamic", "-damping_mass", "30",
                           "-ts_max_time", "1.0"])
            index = lattice_index(ids, cells)
            draw_face(axis, index, position, 0, cells, color)
            measure = wrinkle(index, position, cells, spacing)
            reference = measure if reference is None else reference
            axis.plot([], [], color=color, label="%s: wrinkle %.4f" % (name, measure - reference))
            tip = np.mean(position[index[:, 0] == cells[0], 2] - spacing * index[index[:, 0] == cells[0], 2])
            rows.append(dict(figure="beam, %d g" % g, model=name, status=summary["status"],
                             volume=summary["volume_final"], minimum_volume_ratio=summary["minimum_volume_ratio"],
                             wrinkle=measure - reference, tip=tip))
        axis.set_title("cantilever, E = 400 kPa, nu = 0.3, %d g (damped explicit, t = 1 s)" % g, fontsize=9)
        axis.set_aspect("equal")
        axis.legend(fontsize=8, loc="lower left")
    figure.tight_layout()
    figure.savefig(os.path.join(arguments.out, "beam.png"), dpi=110)

    with open(os.path.join(arguments.out, "paper_figures.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, ["figure", "model", "status", "volume", "minimum_volume_ratio", "wrinkle", "tip"])
        writer.writeheader()
        writer.writerows(rows)
    print("| figure | model | status | volume | min V/V0 | wrinkle (extra 2nd difference / h) | tip z (m) |")
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        print("| %s | %s | %s | %.6g | %.4f | %s | %s |" % (
            row["figure"], row["model"], row["status"], row["volume"], row["minimum_volume_ratio"],
            "%.4f" % row["wrinkle"] if row["wrinkle"] != "" else "-",
            "%.4e" % row["tip"] if "tip" in row else "-"))


if __name__ == "__main__":
    sys.exit(main())
