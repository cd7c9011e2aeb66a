#!/usr/bin/python3
"""Time to solution on a large block: the tissue sample's loading (z0 fixed, gravity, damping_mass
5, E = 20 kPa, nu = 0.4999) on 99^3 cells of 1 mm (10^6 particles), 1 s of simulated time, with the
default integrator (implicit_volume), velocity Verlet and generalized-alpha (dt = 0.01 s, CG with
the cell multigrid), at 1 and 2 ranks. 1 s takes hours with Verlet here, so each method runs a fixed
number of steps after its set-up (--steps for the default, 5x for Verlet, --steps/10 for alpha2),
and twice as many: the difference of the two loop times is the cost per step (the first step's
one-time work, a multigrid set-up, falls out), and the time to solution is extrapolated as
(wall time of the shorter run) + (steps for 1 s - its steps) x (cost per step).
Prints a table; asserts nothing.

    /usr/bin/python3 runs/benchmarks/large_block.py MSS [--steps 20] [--ranks 1,2] [--cells 99]
                                                        [--methods default,verlet,alpha2]
"""
import argparse
import json
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from mss_tools import cases  # noqa: E402

MPIEXEC = "mpiexec --quiet --oversubscribe" + (" --allow-run-as-root" if os.geteuid() == 0 else "")

SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "tissue_sample.yaml")
# (name, options, steps run as a multiple of --steps)
METHODS = [("default", [], 1), ("verlet", ["-ts_type", "verlet"], 5),
           ("alpha2", ["-ts_type", "alpha2", "-ts_dt", "0.01"], 0.1)]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mss")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--ranks", default="1,2")
    parser.add_argument("--cells", type=int, default=99)
    parser.add_argument("--methods", default="default,verlet,alpha2")
    args = parser.parse_args()
    work = tempfile.mkdtemp(prefix="mss-large-block-")
    spacing = 0.1 / args.cells
    print("%-9s %-16s %5s %10s %8s %9s %12s %14s" %
          ("method", "integrator", "ranks", "dt", "steps", "setup_s", "s_per_step", "1s_extrapolated_s"))
    for name, options, multiple in [m for m in METHODS if m[0] in args.methods.split(",")]:
        for ranks in [int(r) for r in args.ranks.split(",")]:
            steps = max(1, round(multiple * args.steps))
            summaries = [run(args, ranks, os.path.join(work, "%s-%d-%d" % (name, ranks, n)), options, n, spacing)
                         for n in (steps, 2 * steps)]
            s = summaries[0]
            per_step = (summaries[1]["loop_seconds"] - s["loop_seconds"]) / (summaries[1]["steps"] - s["steps"])
            steps_for_one_second = math.ceil(1.0 / s["dt"])
            setup = s["wall_seconds"] - s["loop_seconds"]
            print("%-9s %-16s %5d %10.4g %8d %9.2f %12.4g %14.4g" %
                  (name, s["integrator"], ranks, s["dt"], s["steps"], setup, per_step,
                   s["wall_seconds"] + (steps_for_one_second - s["steps"]) * per_step), flush=True)


def run(args, ranks, directory, options, steps, spacing):
    options = [SCENE, "-lattice_cells", "%d,%d,%d" % ((args.cells,) * 3), "-lattice_spacing", repr(spacing),
               "-ts_max_time", "1", "-ts_max_steps", str(steps)] + options
    result, _ = cases.launch(args.mss, options, directory, ranks, MPIEXEC)
    if result.returncode != 0:
        sys.exit("large_block: %s failed:\n%s%s" % (" ".join(result.args), result.stdout, result.stderr))
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


if __name__ == "__main__":
    main()
