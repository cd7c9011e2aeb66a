#!/usr/bin/python3
"""Implicit step cost as the lattice grows and nu goes to 0.4999.

One generalized-alpha step (dt = 0.01 s) of a 1 m cube (n^3 cells, E = 20 kPa, rho = 1000) whose
bonded top plate is being pressed down (1 % over 0.1 s), for n in --sizes and nu in --nu, with the
default linear solver (MUMPS LU up to 20,000 particles; beyond, CG + the cell multigrid at nu > 0.45
and CG + GAMG with the rigid-body near-null space at nu <= 0.45) and with CG + GAMG and CG + the
cell multigrid forced (-linear_solver gamg, cell_multigrid; a forced run the default already made is
not repeated). Prints, from -log_view and summary.json:
Jacobian assemblies and seconds per assembly, Newton iterations, linear iterations per Newton
iteration, and seconds per time step.

    /usr/bin/python3 runs/benchmarks/implicit_scaling.py build-native/mss [--sizes 8,16,32,64] [--nu 0.3,0.4999]
"""
import argparse
import json
import os
import re
import subprocess
import tempfile


def event(log, name):
    match = re.search(r"^%s\s+(\d+)\s+\S+\s+(\S+)" % name, log, re.M)
    return (int(match.group(1)), float(match.group(2))) if match else (0, 0.0)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mss")
    parser.add_argument("--sizes", default="8,16,32,64")
    parser.add_argument("--nu", default="0.3,0.45,0.49,0.4999")
    parser.add_argument("--gamg-sizes", default="8,16,32,64", help="sizes at which GAMG is also forced")
    parser.add_argument("--cell-sizes", default="8,16,32,64", help="sizes at which the cell multigrid is forced")
    parser.add_argument("--timeout", type=int, default=1200)
    arguments = parser.parse_args()
    work = tempfile.mkdtemp(prefix="mss-implicit-scaling.")
    print("| cells | particles | nu | solver | assemblies | s per assembly | Newton its | linear its per Newton | s per step | status |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in map(int, arguments.sizes.split(",")):
        for nu in arguments.nu.split(","):
            solvers = [("default", "", [])]
            if str(n) in arguments.gamg_sizes.split(","):
                solvers.append(("CG + GAMG", "gamg", ["-linear_solver", "gamg", "-ksp_max_it", "5000"]))
            if str(n) in arguments.cell_sizes.split(","):
                solvers.append(("CG + cell multigrid", "cell_multigrid", ["-linear_solver", "cell_multigrid"]))
            chosen = None
            for name, kind, options in solvers:
                if kind == chosen:
                    continue  # the default run was this one
                directory = os.path.join(work, "run")
                command = [arguments.mss, "run", "-lattice_cells", "%d,%d,%d" % (n, n, n), "-lattice_spacing",
                           repr(1.0 / n), "-material_E", "20e3", "-material_nu", nu, "-bc_z0", "fixed", "-bc_z1",
                           "plate", "-bc_z1_displacement", "0,0,-0.01", "-bc_z1_ramp", "0.1", "-ts_type", "alpha2",
                           "-ts_dt", "0.01", "-ts_max_steps", "1", "-ts_max_time", "1", "-output_dir", directory,
                           "-output_overwrite", "true", "-progress_interval", "0", "-log_view"] + options
                try:
                    result = subprocess.run(command, capture_output=True, text=True, timeout=arguments.timeout)
                    log = result.stdout + result.stderr
                except subprocess.TimeoutExpired:
                    print("| %d | - | %s | %s | - | - | - | - | - | timed out after %d s |" % (
                        n ** 3, nu, name, arguments.timeout), flush=True)
                    continue
                with open(os.path.join(directory, "summary.json")) as f:
                    summary = json.load(f)
                if name == "default":
                    chosen = summary.get("linear_solver")
                assemblies, assembly_seconds = event(log, "MssJacobian")
                steps, step_seconds = event(log, "TSStep")
                newton = summary["solver"]["nonlinear_iterations"]
                linear = summary["solver"]["linear_iterations"]
                print("| %d | %d | %s | %s | %d | %.3f | %d | %.1f | %.2f | %s |" % (
                    n ** 3, summary["particles"], nu, name if name != "default" else "default (%s)" % {
                        "direct": "MUMPS LU", "gamg": "CG + GAMG", "cell_multigrid": "CG + cell multigrid"}.get(
                        summary.get("linear_solver"), "?"), assemblies,
                    assembly_seconds / max(assemblies, 1), newton, linear / max(newton, 1),
                    step_seconds / max(steps, 1), summary["status"][:40]), flush=True)


if __name__ == "__main__":
    main()
