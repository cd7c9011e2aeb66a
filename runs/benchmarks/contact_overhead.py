#!/usr/bin/python3
"""What one tool costs on top of the explicit step: a 40^3-cell block (68,921 particles), Verlet at
the same fixed step with and without a sphere (radius 10 h) pressing into its top face, the loop
seconds per step of each (best of --repeat alternating runs) and their ratio. Prints; asserts nothing.

  runs/benchmarks/contact_overhead.py --mss build/mss --mpiexec "mpirun -n 1"
"""
import argparse
import json
import os
import shlex
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def seconds_per_step(args, options, directory):
    """One run's loop seconds per step, and its summary."""
    command = shlex.split(args.mpiexec) + [args.mss, "run", "-lattice_cells", "40,40,40", "-lattice_spacing", "0.001",
                                           "-material_E", "20000", "-material_nu", "0.3", "-bc_z0", "fixed",
                                           "-ts_type", "verlet", "-ts_dt", "2e-6", "-ts_max_time", str(args.steps * 2e-6),
                                           "-output_dir", directory, "-output_overwrite", "true",
                                           "-progress_interval", "0"] + options
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("FAILED: %s\n%s%s" % (" ".join(command), result.stdout, result.stderr))
    with open(os.path.join(directory, "summary.json")) as f:
        s = json.load(f)
    return s["loop_seconds"] / s["steps"], s


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mss", default=os.path.join(ROOT, "build", "mss"))
    parser.add_argument("--mpiexec", default="mpirun -n 1")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--work", default="/tmp/mss-contact-overhead")
    args = parser.parse_args()
    tool = ["-tools", "probe", "-tool_probe_shape", "sphere", "-tool_probe_radius", "0.01",
            "-tool_probe_position", "0.02,0.02,0.05", "-tool_probe_velocity", "0,0,-0.5"]
    plain = touched = float("inf")
    for _ in range(args.repeat):  # alternating, the best of each
        plain = min(plain, seconds_per_step(args, [], os.path.join(args.work, "plain"))[0])
        seconds, s = seconds_per_step(args, tool, os.path.join(args.work, "tool"))
        touched = min(touched, seconds)
    print("without tools: %.4g ms per step; with one sphere (%d particles in contact at the end): %.4g ms per step; "
          "ratio %.3f" % (1e3 * plain, s["tools"]["probe"]["contacts"], 1e3 * touched, touched / plain))


if __name__ == "__main__":
    main()
