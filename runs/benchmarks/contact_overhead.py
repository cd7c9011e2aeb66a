#!/usr/bin/python3
"""What tools cost on top of the explicit step: a 40^3-cell block (68,921 particles), Verlet at the
same fixed step without tools, with one sphere (radius 10 h) pressing into its top face, and with
four such spheres side by side; the loop seconds per step of each (best of --repeat alternating
runs), the ratios, and what each tool beyond the first adds (the detection's shared pass over the
surface is paid once; each tool then tests only the particles of the surface tiles its box
overlaps). Prints; asserts nothing.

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


def spheres(centres):
    """Options for spheres of radius 10 h starting just above the top face at the given (x, y),
    pressing down."""
    names = ["probe%d" % n for n in range(len(centres))]
    options = ["-tools", ",".join(names)]
    for name, (x, y) in zip(names, centres):
        options += ["-tool_%s_shape" % name, "sphere", "-tool_%s_radius" % name, "0.01",
                    "-tool_%s_position" % name, "%r,%r,0.05" % (x, y), "-tool_%s_velocity" % name, "0,0,-0.5"]
    return options


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mss", default=os.path.join(ROOT, "build", "mss"))
    parser.add_argument("--mpiexec", default="mpirun -n 1")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--work", default="/tmp/mss-contact-overhead")
    args = parser.parse_args()
    variants = {"none": [], "one": spheres([(0.02, 0.02)]),
                "four": spheres([(0.01, 0.01), (0.03, 0.01), (0.01, 0.03), (0.03, 0.03)])}
    best = {name: float("inf") for name in variants}
    contacts = {}
    for _ in range(args.repeat):  # alternating, the best of each
        for name, options in variants.items():
            seconds, s = seconds_per_step(args, options, os.path.join(args.work, name))
            best[name] = min(best[name], seconds)
            contacts[name] = sum(tool["contacts"] for tool in s.get("tools", {}).values())
    print("without tools: %.4g ms per step" % (1e3 * best["none"]))
    for name in ("one", "four"):
        print("%s sphere%s (%d particles in contact at the end): %.4g ms per step, ratio %.3f" % (
            name, "" if name == "one" else "s", contacts[name], 1e3 * best[name], best[name] / best["none"]))
    print("each tool beyond the first: %+.2f %% of the step (the first: %+.2f %%)" % (
        100 * (best["four"] - best["one"]) / 3 / best["none"], 100 * (best["one"] - best["none"]) / best["none"]))


if __name__ == "__main__":
    main()
