#!/usr/bin/python3
"""Every instruction-set path of the explicit hot loop gives the same run, for CTest (simd_paths):

    simd_paths_check.py MSS WORKDIR

runs/benchmarks/explicit_step.yaml reduced to 12^3 cells and 200 steps with -simd baseline, avx2
and avx512 (each where the processor has it; -simd auto must pick the best): the final positions
agree within 1e-12 relative (the paths differ by fused multiply-adds and the reciprocal square
root's refinement, i.e. by round-off), and summary.json names the path used.
"""
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "benchmarks", "explicit_step.yaml")


def cpu_flags():
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("flags"):
                return set(line.split(":", 1)[1].split())
    return set()


def main():
    mss, workdir = sys.argv[1:3]
    shutil.rmtree(workdir, ignore_errors=True)
    flags = cpu_flags()
    paths = ["baseline"] + (["avx2"] if {"avx2", "fma"} <= flags else []) + \
        (["avx512"] if {"avx512f", "avx512dq", "avx512vl"} <= flags else [])
    finals, failures = {}, 0
    for path in paths + ["auto"]:
        directory = os.path.join(workdir, path)
        result = subprocess.run([mss, "run", SCENE, "-lattice_cells", "12,12,12", "-ts_max_steps", "200", "-simd", path,
                                 "-output_dir", directory], capture_output=True, text=True)
        if result.returncode != 0:
            sys.exit("FAILED: -simd %s: %s%s" % (path, result.stdout, result.stderr))
        with open(os.path.join(directory, "summary.json")) as f:
            used = json.load(f)["simd"]
        expected = paths[-1] if path == "auto" else path
        if used != expected:
            print("FAILED: -simd %s ran the %s path, expected %s" % (path, used, expected))
            failures += 1
        with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
            finals[path] = f["position"][...][np.argsort(f["particle_id"][...])]
    scale = np.abs(finals["baseline"]).max()
    for path in paths[1:] + ["auto"]:
        difference = np.abs(finals[path] - finals["baseline"]).max() / scale
        print("-simd %-8s against baseline: final positions differ by %.1e relative" % (path, difference))
        failures += not difference < 1e-12
    print("paths this processor runs: %s" % ", ".join(paths))
    return failures


if __name__ == "__main__":
    sys.exit(main())
