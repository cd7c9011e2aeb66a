#!/usr/bin/python3
"""ts_type implicit_volume on the tissue sample (runs/benchmarks/tissue_sample.yaml), for CTest:

    implicit_volume_check.py MPIEXEC MSS WORKDIR

1. Stable at its estimated stable step (the springs' own, whatever nu) for nu = 0.4999 and
   0.49999: 1 s of simulated time ends "ok" with no cell below V/V0 = 0.999.
2. Converges under step refinement: the error against a 16 times smaller step at t = 0.5 s falls
   with each halving of the step, at a measured order of at least 1.8 between the finest pair
   (second order: the leapfrog, SHAKE-type pressure and trapezoidal mass damping).
3. Keeps the volume at least as well as velocity Verlet: over 0.2 s of the sagging sample the
   largest deviation of the body's volume from V0 is no larger than Verlet's. (The largest local
   compression of a cell, 1 - min V/V0, is printed, not asserted: in this transient it is the
   material's response to the sudden load, which Verlet resolves with pressure waves and
   implicit_volume without them, not a loss of volume.)
"""
import csv
import json
import math
import os
import shutil
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from run_checks import run as run_mss  # noqa: E402

SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "benchmarks", "tissue_sample.yaml")


def run(mpiexec, mss, directory, options, ranks=2):
    run_mss(mpiexec, mss, ranks, SCENE, directory, options)
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def positions(directory):
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        return f["position"][...][np.argsort(f["particle_id"][...])]


def history(directory):
    with open(os.path.join(directory, "history.csv")) as f:
        rows = list(csv.DictReader(f))
    return (np.array([float(r["volume"]) for r in rows]), np.array([float(r["minimum_volume_ratio"]) for r in rows]))


def stability(mpiexec, mss, workdir):
    failures = 0
    for nu in ("0.4999", "0.49999"):
        directory = os.path.join(workdir, "stable-" + nu)
        probe = run(mpiexec, mss, directory, ["-ts_type", "implicit_volume", "-material_nu", nu, "-ts_max_steps", "1"])
        s = run(mpiexec, mss, directory, ["-ts_type", "implicit_volume", "-material_nu", nu, "-ts_max_time", "1",
                                          "-ts_dt", repr(probe["stable_dt"])])
        ok = s["status"] == "ok" and s["minimum_volume_ratio"] > 0.999
        print("nu = %s at the estimated stable step %.4g s: %s, %d steps, min V/V0 %.6f" %
              (nu, probe["stable_dt"], s["status"], s["steps"], s["minimum_volume_ratio"]))
        failures += not ok
    return failures


def convergence(mpiexec, mss, workdir):
    probe = run(mpiexec, mss, os.path.join(workdir, "probe"), ["-ts_type", "implicit_volume", "-ts_max_steps", "1"])
    base = ["-ts_type", "implicit_volume", "-ts_max_time", "0.5"]
    reference = os.path.join(workdir, "reference")
    run(mpiexec, mss, reference, base + ["-ts_dt", repr(probe["dt"] / 16)])
    x_reference = positions(reference)
    errors = []
    for level in range(3):
        directory = os.path.join(workdir, "level%d" % level)
        run(mpiexec, mss, directory, base + ["-ts_dt", repr(probe["dt"] / 2 ** level)])
        errors.append(np.abs(positions(directory) - x_reference).max())
    orders = [math.log2(errors[k] / errors[k + 1]) for k in range(2)]
    print("position error at t = 0.5 s for dt, dt/2, dt/4 (dt = %.4g s): %s; observed orders %s" %
          (probe["dt"], ", ".join("%.3e" % e for e in errors), ", ".join("%.2f" % p for p in orders)))
    return int(not (errors[0] > errors[1] > errors[2] and orders[1] >= 1.8))


def volume(mpiexec, mss, workdir):
    deviations = {}
    for integrator in ("verlet", "implicit_volume"):
        directory = os.path.join(workdir, "volume-" + integrator)
        run(mpiexec, mss, directory, ["-ts_type", integrator, "-ts_max_time", "0.2", "-output_interval", "0.002"])
        total, minimum = history(directory)
        deviations[integrator] = (np.abs(total / 1e-3 - 1).max(), (1 - minimum).max())
        print("%s: largest |V/V0 - 1| of the body %.3e, largest 1 - min V/V0 of a cell %.3e" %
              ((integrator,) + deviations[integrator]))
    v, i = deviations["verlet"], deviations["implicit_volume"]
    return int(not i[0] <= v[0])


def main():
    mpiexec, mss, workdir = sys.argv[1:4]
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    failures = 0
    for check in (stability, convergence, volume):
        result = check(mpiexec, mss, workdir)
        if result:
            print("FAILED: %s" % check.__name__)
        failures += result
    return failures


if __name__ == "__main__":
    sys.exit(main())
