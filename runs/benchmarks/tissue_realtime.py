#!/usr/bin/python3
"""Real time on the tissue sample: 10 s of simulated time of runs/benchmarks/tissue_sample.yaml
(10 x 10 x 10 cells of 1 cm, rho = 1000, z0 fixed, gravity, damping_mass 5) with the default
integrator and step, at 1 and 2 ranks, for E = 20 kPa with nu = 0.4999, 0.49 and 0.49999 and for
E = 400 kPa, nu = 0.3. The error is max |x - x_reference| over the particles divided by the largest
displacement of the reference, where the reference is the same scene with the default integrator
at a 4 times smaller step (its own error is about 1/4^order of the default step's). Prints a table;
asserts nothing.

    /usr/bin/python3 runs/benchmarks/tissue_realtime.py MSS [--verlet] [--ranks 1,2]

--verlet also runs velocity Verlet (ts_type verlet, its default step) on the nu = 0.4999 sample.
"""
import argparse
import json
import os
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from mss_tools import cases  # noqa: E402

SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "tissue_sample.yaml")
MATERIALS = [("20e3", "0.4999"), ("20e3", "0.49"), ("20e3", "0.49999"), ("400e3", "0.3")]


MPIEXEC = "mpiexec --quiet --oversubscribe" + (" --allow-run-as-root" if os.geteuid() == 0 else "")


def run(mss, ranks, directory, options):
    result, _ = cases.launch(mss, [SCENE] + options, directory, ranks, MPIEXEC)
    if result.returncode != 0:
        sys.exit("tissue_realtime: %s failed:\n%s%s" % (" ".join(result.args), result.stdout, result.stderr))
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def final_positions(directory):
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        order = np.argsort(f["particle_id"][...])
        return f["particle_id"][...][order], f["position"][...][order]


def relative_error(directory, reference, spacing=0.01, particles_per_row=11):
    _, x = final_positions(directory)
    ids, r = final_positions(reference)
    n = particles_per_row
    rest = spacing * np.stack([ids % n, (ids // n) % n, ids // (n * n)], axis=1)
    return np.abs(x - r).max() / np.abs(r - rest).max()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mss")
    parser.add_argument("--verlet", action="store_true")
    parser.add_argument("--ranks", default="1,2")
    args = parser.parse_args()
    ranks = [int(r) for r in args.ranks.split(",")]
    work = tempfile.mkdtemp(prefix="mss-tissue-")
    print("%-10s %-8s %-16s %5s %10s %8s %9s %9s %10s" %
          ("E", "nu", "integrator", "ranks", "dt", "steps", "wall_s", "loop_s", "rel_error"))
    for E, nu in MATERIALS:
        options = ["-material_E", E, "-material_nu", nu]
        probe = run(args.mss, 1, os.path.join(work, "probe"), options + ["-ts_max_steps", "1"])
        reference = os.path.join(work, "reference")
        run(args.mss, 1, reference, options + ["-ts_dt", repr(probe["dt"] / 4)])
        variants = [[]] + ([["-ts_type", "verlet"]] if args.verlet and nu == "0.4999" else [])
        for extra in variants:  # Verlet against the same reference (the default's at dt/4)
            for r in ranks:
                directory = os.path.join(work, "run")
                s = run(args.mss, r, directory, options + extra)
                print("%-10s %-8s %-16s %5d %10.4g %8d %9.3f %9.3f %10.2e" %
                      (E, nu, s["integrator"], r, s["dt"], s["steps"], s["wall_seconds"], s["loop_seconds"],
                       relative_error(directory, reference)), flush=True)


if __name__ == "__main__":
    main()
