#!/usr/bin/python3
"""Dynamic accuracy of the default integrator, for CTest (cantilever_frequency):

    cantilever_frequency_check.py MPIEXEC MSS EIGENFREQUENCY WORKDIR [RANKS]

The cantilever of runs/beam.yaml (20 x 4 x 4 cells of 5 mm, E = 400 kPa, clamped at x = 0) at
nu = 0.4999, where the default integrator is implicit_volume, released from rest under a small
gravity (g / 10: the response stays linear) and left to oscillate without damping. The first
bending frequency fitted to the tip's vertical displacement (history.csv, x1_displacement_z: a
least-squares fit of a + b cos(w t) + c sin(w t) over six periods) must match the lattice's own
first eigenfrequency (EIGENFREQUENCY: the assembled stiffness and lumped mass, a dense solve)
within 1 %.
"""
import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from run_checks import run  # noqa: E402

CELLS, SPACING, E, NU, DENSITY = "20,4,4", "0.005", "400e3", "0.4999", "1000"


def fit_residual(t, z, omega):
    basis = np.stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)], axis=1)
    coefficients, *_ = np.linalg.lstsq(basis, z, rcond=None)
    return np.sum((basis @ coefficients - z) ** 2)


def fitted_frequency(t, z, guess):
    omegas = 2 * np.pi * guess * np.linspace(0.8, 1.2, 401)
    best = omegas[np.argmin([fit_residual(t, z, w) for w in omegas])]
    low, high = best - (omegas[1] - omegas[0]), best + (omegas[1] - omegas[0])
    golden = (np.sqrt(5) - 1) / 2
    for _ in range(60):
        a, b = high - golden * (high - low), low + golden * (high - low)
        if fit_residual(t, z, a) < fit_residual(t, z, b):
            high = b
        else:
            low = a
    return 0.5 * (low + high) / (2 * np.pi)


def main():
    mpiexec, mss, eigen, workdir = sys.argv[1:5]
    ranks = sys.argv[5] if len(sys.argv) > 5 else "2"
    scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "beam.yaml")
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    result = subprocess.run([eigen, "-cells", CELLS, "-spacing", SPACING, "-E", E, "-nu", NU, "-density", DENSITY,
                             "-count", "1"], capture_output=True, text=True, check=True)
    lattice_frequency = float(result.stdout.split()[1])
    periods = 6
    directory = os.path.join(workdir, "run")
    run(mpiexec, mss, ranks, scene, directory,
        ["-problem", "dynamic", "-load_steps", "1", "-lattice_cells", CELLS, "-lattice_spacing", SPACING,
         "-material_E", E, "-material_nu", NU, "-material_density", DENSITY, "-gravity", "0,0,-0.981",
         "-ts_max_time", repr(periods / lattice_frequency), "-output_interval", repr(1 / (60 * lattice_frequency))])
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(directory, "history.csv")) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time"]) for r in rows])
    z = np.array([float(r["x1_displacement_z"]) for r in rows])
    measured = fitted_frequency(t, z, lattice_frequency)
    error = abs(measured / lattice_frequency - 1)
    print("integrator %s (%s), dt %.4g s, %d steps; tip amplitude %.3g m" %
          (summary["integrator"], summary.get("integrator_choice", ""), summary["dt"], summary["steps"],
           0.5 * (z.max() - z.min())))
    print("first bending frequency: lattice eigenvalue %.6f Hz, tip oscillation %.6f Hz, relative error %.2e" %
          (lattice_frequency, measured, error))
    failures = 0
    if summary["integrator"] != "implicit_volume" or not summary.get("integrator_choice", "").startswith("default"):
        print("FAILED: the default integrator at nu = 0.4999 should be implicit_volume")
        failures += 1
    if not error < 0.01:
        print("FAILED: the tip frequency is off by more than 1 %")
        failures += 1
    return failures


if __name__ == "__main__":
    sys.exit(main())
