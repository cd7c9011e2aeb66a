#!/usr/bin/python3
"""Checks the explicit stable-step estimate of mss against the measured limit.

For each (E, nu): a free 4x4x4 block released from a 1 % stretch is integrated with velocity
Verlet (or --ts_type implicit_volume, whose estimate leaves the volume term out; only nu > 1/4)
for a fixed number of steps at a given dt (-force_dt true); the run is stable when mss
reports no blow-up (non-finite state, energy growth, inverted cell). Bisection on dt finds the
measured limit; the estimate (summary.json stable_dt) must be safe (below the measured limit) and
within a factor 2 of it. Prints a table; exit code 1 if a case fails.

    /usr/bin/python3 python/mss_tools/stable_step.py MSS [MPIEXEC] [--steps N] [--iterations K] [--work DIR]
                                                     [--ts_type verlet|implicit_volume]
"""
import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import tempfile

CASES = [(1e3, 0.3), (20e3, 0.3), (20e3, 0.45), (20e3, 0.49), (20e3, 0.4999), (10e6, 0.4999), (10e6, 0.25),
         (20e3, 0.05)]


def run(arguments, directory, E, nu, dt, steps):
    launcher = shlex.split(arguments.mpiexec) + ["-n", "1"] if arguments.mpiexec else []
    command = launcher + [arguments.mss, "run", "-lattice_cells", "4,4,4",
                                                "-lattice_spacing", "0.01", "-material_E", str(E), "-material_nu",
                                                str(nu), "-initial_stretch", "0.01,0,0", "-force_dt", "true",
                                                "-ts_max_steps", str(steps), "-ts_max_time", "1e9",
                                                "-output_dir", directory, "-output_overwrite", "true",
                                                "-progress_interval", "0", "-ts_type", arguments.ts_type]
    if dt:
        command += ["-ts_dt", repr(dt)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    return summary, result.returncode


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mss")
    parser.add_argument("mpiexec", nargs="?", default="",
                        help="launcher, e.g. 'mpiexec --quiet'; default: run the binary directly (one rank)")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--iterations", type=int, default=12, help="bisection steps")
    parser.add_argument("--work", default=None)
    parser.add_argument("--ts_type", default="verlet", choices=["verlet", "implicit_volume"])
    arguments = parser.parse_args()
    work = arguments.work or tempfile.mkdtemp(prefix="mss-stable-dt.")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    directory = os.path.join(work, "run")
    failures = 0
    print("%10s %8s %12s %12s %8s %s" % ("E (Pa)", "nu", "estimate", "measured", "ratio", "verdict"))
    for E, nu in CASES:
        if arguments.ts_type == "implicit_volume" and nu <= 0.25:
            continue
        summary, _ = run(arguments, directory, E, nu, None, 1)
        estimate = summary["stable_dt"]
        stable = lambda dt: run(arguments, directory, E, nu, dt, arguments.steps)[0]["status"] == "ok"
        low, high = estimate * 0.5, estimate * 4.0
        if not stable(low):
            low = 0.0
        while stable(high) and high < estimate * 64:
            low, high = high, high * 2
        for _ in range(arguments.iterations):
            middle = 0.5 * (low + high)
            if stable(middle):
                low = middle
            else:
                high = middle
        measured = 0.5 * (low + high)
        ok = estimate <= low and measured <= 2.0 * estimate
        failures += not ok
        print("%10.3g %8.4f %12.4e %12.4e %8.3f %s" % (E, nu, estimate, measured, measured / estimate,
                                                    "ok" if ok else "FAILED"))
    shutil.rmtree(work, ignore_errors=True)
    print("PASSED" if failures == 0 else "FAILED")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
