#!/usr/bin/python3
"""A partial incision in a stretched sheet against the opening of a through-crack in a plate.

The sheet: W x W in the x-z plane (W = 40 mm), one cell thick (plane stress), E = 20 kPa,
nu = 0.3; z0 and z1 are rollers, z1 pulled by a strain eps = 1 % over 0.3 s (mass-damped, then
held). First a blade (its axis through the thickness) sweeps along x across the middle, from
x = W/2 - a to W/2 + a (a = W/8), a quarter cell above a row of faces: it separates 2a/h faces of
normal z, a central slit of length 2a. At the end the opening of the slit, z(upper side) -
z(lower side) at each lattice point along it, is compared with the crack-opening displacement of
a central through-crack in a plate of width W under the remote stress sigma (the reaction on z1
over the section W h; plane stress, the secant finite-width factor):

    delta(x) = 4 sigma / E sqrt(a^2 - x^2) sqrt(sec(pi a / W))

at two resolutions (h = W/40 and W/80). Prints the table; --check makes it a test (the centre
opening within 10 % of the formula at the fine resolution, and closer at the fine than at the
coarse one).

  runs/validation/crack_opening.py --mss build/mss --mpiexec "mpirun -n 2"
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys

import h5py
import numpy as np

W = 0.04
EPS = 0.01
E = 20000.0


def run(args, cells, directory):
    h = W / cells
    a = W / 8
    z_slit = (cells // 2 + 0.25) * h  # a quarter cell above the faces between rows cells/2 - 1 and cells/2
    speed = 2 * a / 0.05
    options = ["-lattice_cells", "%d,1,%d" % (cells, cells), "-lattice_spacing", repr(h),
               "-material_E", repr(E), "-material_nu", "0.3", "-material_density", "1000",
               "-bc_z0", "roller", "-bc_z1", "roller", "-bc_z1_displacement", "0,0,%r" % (EPS * W),
               "-bc_z1_ramp", "0.3", "-damping_mass", "60",
               "-tools", "blade", "-tool_blade_shape", "capsule", "-tool_blade_radius", repr(0.01 * h),
               "-tool_blade_length", repr(4 * h), "-tool_blade_axis", "0,1,0",
               "-tool_blade_path", "0,%r,%r,%r;0.05,%r,%r,%r" % (W / 2 - a, 0.5 * h, z_slit, W / 2 + a, 0.5 * h, z_slit),
               "-tool_blade_cuts", "true", "-ts_type", "verlet", "-ts_max_time", "0.6",
               "-output_dir", directory, "-output_overwrite", "true", "-progress_interval", "0"]
    command = shlex.split(args.mpiexec) + [args.mss, "run"] + options
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("FAILED: %s\n%s%s" % (" ".join(command), result.stdout, result.stderr))
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        ids, x = f["particle_id"][...], f["position"][...]
    # the slit's lattice points: the original particle below, its copy above (ids past the points)
    h = W / cells
    nx, ny = cells + 1, 2
    points = nx * ny * (cells + 1)
    k = cells // 2
    by_id = dict(zip(ids.tolist(), range(len(ids))))
    profile = []
    for c, particle in enumerate(ids):
        if particle < points:
            continue
        offset = particle - points
        cell, corner = offset // 8, offset % 8
        i, kk = cell % cells, cell // cells  # one cell thick: j = 0
        pi, pk = i + (corner & 1), kk + (corner >> 2)
        if pk != k or ((corner >> 1) & 1):
            continue  # the y = h side is the same opening: take the y = 0 points
        original = pi + nx * (0 + ny * pk)
        opening = x[c, 2] - x[by_id[original], 2]
        profile.append((pi * h - W / 2, abs(opening)))
    profile.sort()
    with open(os.path.join(directory, "summary.json")) as f:
        sigma = json.load(f)["faces"]["z1"]["reaction"][2] / (W * h)
    return np.array(profile), sigma


def analytic(xs, sigma):
    a = W / 8
    factor = math.sqrt(1 / math.cos(math.pi * a / W))
    return 4 * sigma / E * np.sqrt(np.maximum(a * a - xs * xs, 0)) * factor


def plot(curves, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(figsize=(6, 4))
    a = W / 8
    fine = np.linspace(-a, a, 201)
    for (cells, xs, opening, sigma), marker in zip(curves, ("o", "s")):
        axes.plot(xs * 1e3, opening * 1e3, marker, label="mss, h = %g mm" % (W / cells * 1e3))
    axes.plot(fine * 1e3, analytic(fine, curves[-1][3]) * 1e3, "k-", label="through-crack formula")
    axes.set_xlabel("x along the slit (mm)")
    axes.set_ylabel("opening (mm)")
    axes.set_title("incision of 10 mm in a 40 mm sheet, 1 % strain")
    axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mss", default="build/mss")
    parser.add_argument("--mpiexec", default="mpirun -n 1")
    parser.add_argument("--work", default="output/crack-opening")
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--plot", help="write a figure of the openings to this PNG file")
    args = parser.parse_args()
    print("sheet %g mm wide, slit 2a = %g mm, strain %g: opening (mm) along the slit" % (W * 1e3, W / 4 * 1e3, EPS))
    ratios, curves = [], []
    for cells in (40, 80):
        profile, sigma = run(args, cells, os.path.join(args.work, "cells-%d" % cells))
        if len(profile) == 0:
            sys.exit("FAILED: no slit at %d cells" % cells)
        xs, opening = profile[:, 0], profile[:, 1]
        reference = analytic(xs, sigma)
        centre = np.argmin(np.abs(xs))
        inner = np.abs(xs) < 0.75 * W / 8
        error = np.sqrt(np.sum((opening[inner] - reference[inner]) ** 2) / np.sum(reference[inner] ** 2))
        ratio = opening[centre] / reference[centre]
        ratios.append(ratio)
        curves.append((cells, xs, opening, sigma))
        print("h = %.3g mm: %d slit points, remote stress %.4g Pa (E eps = %.4g); centre opening %.4g mm, "
              "formula %.4g mm (ratio %.3f); L2 error over |x| < 3a/4: %.3f" % (
                  W / cells * 1e3, len(xs), sigma, E * EPS, opening[centre] * 1e3, reference[centre] * 1e3, ratio,
                  error))
    if args.plot:
        plot(curves, args.plot)
    if args.check:
        if not (abs(ratios[1] - 1) < 0.1 and abs(ratios[1] - 1) <= abs(ratios[0] - 1) + 0.02):
            sys.exit("FAILED: the opening does not approach the formula (ratios %s)" % ratios)
        print("crack opening check passed")


if __name__ == "__main__":
    main()
