#!/usr/bin/python3
"""Interactive rate of the live loop: runs/tools/live_probe.yaml (the 1,000-cell tissue sample,
10 x 10 x 10 cells of 1 cm, E = 20 kPa, nu = 0.4999) with a probe driven at 1 kHz by
runs/tools/tool_client.py along a circle, at 1 and 2 ranks. Prints the wall seconds per 1 ms of
simulated time (one sample: median, 99th percentile, largest), whole and less the wait for the
client, as summary.json records them. Prints; asserts nothing.

  runs/benchmarks/interactive_rate.py --mss build/mss --mpiexec "mpirun" --seconds 2
"""
import argparse
import json
import os
import shlex
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mss", default=os.path.join(ROOT, "build", "mss"))
    parser.add_argument("--mpiexec", default="mpirun")
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds")
    parser.add_argument("--ranks", default="1,2")
    parser.add_argument("--work", default="/tmp/mss-interactive")
    parser.add_argument("--options", default="", help="more mss options, e.g. \"-pressure_iterations 1\"")
    args = parser.parse_args()
    print("| ranks | samples | wall per 1 ms: median | p99 | max | less the client: median | p99 | dt (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for ranks in [int(r) for r in args.ranks.split(",")]:
        directory = os.path.join(args.work, "np%d" % ranks)
        socket_path = "/tmp/mss-interactive-%d.sock" % os.getpid()
        client = subprocess.Popen([sys.executable, os.path.join(ROOT, "runs", "tools", "tool_client.py"), "--socket",
                                   socket_path, "--start", "0.05,0.05,0.1201", "--output",
                                   os.path.join(args.work, "forces-np%d.csv" % ranks)], stdout=subprocess.DEVNULL)
        command = shlex.split(args.mpiexec) + ["-n", str(ranks), args.mss, "run",
                                               os.path.join(ROOT, "runs", "tools", "live_probe.yaml"),
                                               "-tool_probe_input", socket_path, "-ts_max_time", str(args.seconds),
                                               "-output_dir", directory, "-output_overwrite", "true",
                                               "-progress_interval", "0"] + shlex.split(args.options)
        result = subprocess.run(command, capture_output=True, text=True)
        client.wait(timeout=60)
        if result.returncode != 0:
            sys.exit("FAILED: %s\n%s%s" % (" ".join(command), result.stdout, result.stderr))
        with open(os.path.join(directory, "summary.json")) as f:
            s = json.load(f)
        probe = s["tools"]["probe"]
        whole, compute = probe["sample_wall_seconds"], probe["sample_compute_seconds"]
        print("| %d | %d | %.3g ms | %.3g ms | %.3g ms | %.3g ms | %.3g ms | %.3g |" %
              (ranks, probe["samples"], 1e3 * whole["median"], 1e3 * whole["p99"], 1e3 * whole["max"],
               1e3 * compute["median"], 1e3 * compute["p99"], s["dt"]), flush=True)


if __name__ == "__main__":
    main()
