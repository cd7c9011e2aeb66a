#!/usr/bin/python3
"""Hertz indentation: a frictionless rigid sphere (radius R) pressed into a block, static load steps
to a depth of R/10, at nu = 0.3 and 0.49 and three lattice spacings h = R/5, R/10, R/15 (the
block's size fixed in units of R: a quarter model 2.4 R x 2.4 R x 1.6 R, rollers on the symmetry
planes, the bottom fixed). Prints a table of F / F_Hertz at each depth, with
F_Hertz = 4/3 E/(1 - nu^2) R^1/2 d^3/2 (a half-space), and of F / F_layer, Hertz corrected for a
layer of thickness t bonded to a rigid base (Dimitriadis et al., Biophys. J. 82, 2002, eq. 12:
a series in chi = sqrt(R d) / t; the block's finite width is in neither reference), and the
exponent of F(d) fitted over the deeper half; writes docs/images/hertz_indentation.png.
--reuse takes the histories of an earlier run in --work instead of running mss again; --scale S
makes the block S times wider and thicker (the finite-size part of the difference to Hertz), and
--nu picks the Poisson's ratios, --refinements the values of R/h, --options adds mss options to the
static runs (a linear solver for the large blocks), --dynamic also runs the quasi-static dynamic
indentation (the default integrator, the sphere pressed over 0.3 s, mass-damped, 0.2 s to settle)
and prints its final force over the static one.

  runs/validation/hertz_indentation.py --mss build/mss --mpiexec "mpirun -n 2" --work /tmp/hertz
"""
import argparse
import csv
import json
import math
import os
import shlex
import subprocess
import sys

import numpy as np

E, R = 1e4, 0.01


def bonded_layer_factor(nu, chi):
    """Dimitriadis et al. (2002), eq. 12: F / F_Hertz for a bonded layer."""
    alpha = -(1.2876 - 1.4678 * nu + 1.3442 * nu * nu) / (1 - nu)
    beta = (0.6387 - 1.0277 * nu + 1.5164 * nu * nu) / (1 - nu)
    pi = math.pi
    return (1 - 2 * alpha / pi * chi + 4 * alpha ** 2 / pi ** 2 * chi ** 2
            - 8 / pi ** 3 * (alpha ** 3 + 4 * pi ** 2 / 15 * beta) * chi ** 3
            + 16 * alpha / pi ** 4 * (alpha ** 3 + 3 * pi ** 2 / 5 * beta) * chi ** 4)


def block(args, refinement):
    """The quarter block's cells and top for R/h = refinement."""
    cells = [round(2.4 * args.scale * refinement), round(2.4 * args.scale * refinement),
             round(1.6 * args.scale * refinement)]
    return cells, cells[2] * R / refinement


def mss_command(args, nu, refinement, directory, problem):
    cells, top = block(args, refinement)
    command = shlex.split(args.mpiexec) + [
        args.mss, "run", "-lattice_cells", ",".join(map(str, cells)), "-lattice_spacing", repr(R / refinement),
        "-material_E", repr(E), "-material_nu", repr(nu), "-bc_x0", "roller", "-bc_y0", "roller", "-bc_z0", "fixed",
        "-tools", "probe", "-tool_probe_shape", "sphere", "-tool_probe_radius", repr(R),
        "-tool_probe_position", "0,0,%r" % (top + R), "-tool_probe_displacement", "0,0,%r" % (-0.1 * R),
        "-output_dir", directory, "-output_overwrite", "true", "-progress_interval", "0"]
    if problem == "static":
        return command + ["-problem", "static", "-load_steps", "8", "-output_interval", "1"] + shlex.split(args.options)
    # quasi-static dynamics: the sphere pressed over 0.3 s, mass-damped, 0.2 s to settle
    return command + ["-problem", "dynamic", "-tool_probe_ramp", "0.3", "-ts_max_time", "0.5", "-damping_mass", "30",
                      "-output_interval", "0"]


def execute(command, directory, reuse, check):
    """Runs mss unless reuse finds the output of an earlier run (check: its file); returns stdout."""
    if reuse and os.path.exists(os.path.join(directory, check)):
        path = os.path.join(directory, "stdout.txt")
        return open(path).read() if os.path.exists(path) else ""
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("FAILED: %s\n%s%s" % (" ".join(command), result.stdout, result.stderr))
    open(os.path.join(directory, "stdout.txt"), "w").write(result.stdout)
    return result.stdout


def run(args, nu, refinement):
    _, top = block(args, refinement)
    directory = os.path.join(args.work, "nu%g-h%g" % (nu, refinement) + ("-scale%g" % args.scale if args.scale != 1 else ""))
    stdout = execute(mss_command(args, nu, refinement, directory, "static"), directory, args.reuse, "history.csv")
    rows = list(csv.DictReader(open(os.path.join(directory, "history.csv"))))[1:]
    depth = np.array([top + R - float(r["tool_probe_z"]) for r in rows])
    force = np.array([4 * float(r["tool_probe_force_z"]) for r in rows])
    hertz = 4 / 3 * E / (1 - nu * nu) * math.sqrt(R) * depth ** 1.5
    deep = depth >= 0.05 * R - 1e-12
    exponent = np.polyfit(np.log(depth[deep]), np.log(force[deep]), 1)[0]
    iterations = [int(line.split()[-4]) for line in stdout.splitlines() if "Newton iterations" in line]
    layer = hertz * bonded_layer_factor(nu, np.sqrt(R * depth) / top)
    return depth, force, hertz, layer, exponent, iterations


def run_dynamic(args, nu, refinement):
    """The quasi-static dynamic indentation: its final force, integrator and loop seconds."""
    directory = os.path.join(args.work, "dynamic-nu%g-h%g" % (nu, refinement) +
                             ("-scale%g" % args.scale if args.scale != 1 else ""))
    execute(mss_command(args, nu, refinement, directory, "dynamic"), directory, args.reuse, "summary.json")
    summary = json.load(open(os.path.join(directory, "summary.json")))
    return 4 * summary["tools"]["probe"]["force"][2], summary["integrator"], summary["loop_seconds"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mss", default="build/mss")
    parser.add_argument("--mpiexec", default="mpirun -n 2")
    parser.add_argument("--work", default="/tmp/mss-hertz")
    parser.add_argument("--refinements", default="5,10,15")
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--nu", default="0.3,0.49")
    parser.add_argument("--options", default="", help="more mss options, e.g. \"-linear_solver cell_multigrid\"")
    parser.add_argument("--figure", default=os.path.join(os.path.dirname(__file__), "..", "..", "docs", "images",
                                                         "hertz_indentation.png"))
    parser.add_argument("--dynamic", action="store_true",
                        help="also the quasi-static dynamic indentation, its final force against the static one")
    args = parser.parse_args()
    results = {}
    print("| nu | R/h | cells | F/F_Hertz at d = R/40 | R/20 | 3R/40 | R/10 | F/F_layer at R/40 | R/20 | 3R/40 | R/10 | "
          "exponent | Newton iterations per load step |" + (" dynamic / static at R/10 | integrator | loop s |"
                                                              if args.dynamic else ""))
    print("|---" * (13 + 3 * args.dynamic) + "|")
    for nu in [float(v) for v in args.nu.split(",")]:
        for refinement in [float(r) for r in args.refinements.split(",")]:
            depth, force, hertz, layer, exponent, iterations = run(args, nu, refinement)
            results[(nu, refinement)] = (depth, force, hertz)
            cells = block(args, refinement)[0]
            row = "| %g | %g | %s | %s | %s | %.3f | %s |" % (
                nu, refinement, "{:,}".format(cells[0] * cells[1] * cells[2]),
                " | ".join("%.3f" % (force / hertz)[n] for n in (1, 3, 5, 7)),
                " | ".join("%.3f" % (force / layer)[n] for n in (1, 3, 5, 7)), exponent, ",".join(map(str, iterations)))
            if args.dynamic:
                dynamic, integrator, seconds = run_dynamic(args, nu, refinement)
                row += " %.6f | %s | %.1f |" % (dynamic / force[-1], integrator, seconds)
            print(row, flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    thickness = 1.6 * args.scale * R
    for axis, nu in zip(axes, (0.3, 0.49)):
        for (n, refinement), (depth, force, hertz) in results.items():
            if n == nu:
                axis.plot(depth / R, force, "o-", label="mss, h = R/%g" % refinement)
        d = np.linspace(0, 0.1 * R, 50)
        axis.plot(d / R, 4 / 3 * E / (1 - nu * nu) * math.sqrt(R) * d ** 1.5, "k--", label="Hertz (half-space)")
        axis.plot(d / R, 4 / 3 * E / (1 - nu * nu) * math.sqrt(R) * d ** 1.5 *
                  bonded_layer_factor(nu, np.sqrt(R * d) / thickness), "k:",
                  label="Hertz, bonded layer t = %g R" % (thickness / R))
        axis.set_title("nu = %g, quarter block %g R x %g R x %g R" % (nu, 2.4 * args.scale, 2.4 * args.scale,
                                                                      1.6 * args.scale))
        axis.set_xlabel("depth d / R")
        axis.set_ylabel("force (N)")
        axis.legend()
    figure.tight_layout()
    figure.savefig(args.figure, dpi=120)
    print("figure:", args.figure)


if __name__ == "__main__":
    main()
