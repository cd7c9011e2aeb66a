#!/usr/bin/python3
"""Reproducibility, for CTest (reproducibility):

    reproducibility_check.py MPIEXEC MSS WORKDIR DYNAMIC_SCENE STATIC_SCENE

1. The same run twice gives bitwise the same final.h5, at 1, 2, 3 and 4 ranks, for every
   integrator (verlet, implicit_volume, basicsymplectic, rk, alpha2, beuler, Crank-Nicolson, bdf), static solves,
   and the iterative solvers (GAMG and the cell multigrid, static and alpha2).
2. A restart from a checkpoint reaches bitwise the final state of the uninterrupted run at 2, 3
   and 4 ranks (verlet, implicit_volume, alpha2, bdf).
DYNAMIC_SCENE: a small dynamic scene with checkpoints (tests/scenes/checkpoint_block.yaml);
STATIC_SCENE: a small static one (runs/beam.yaml).
"""
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from run_checks import checkpoints_in, compare_final, restart, run  # noqa: E402

SHORT = ["-ts_max_time", "0.05", "-checkpoint_interval", "0"]
CONFIGURATIONS = [
    ("verlet", SHORT + ["-ts_type", "verlet"]),
    ("implicit_volume", SHORT),  # the scene's default (nu = 0.45)
    ("basicsymplectic", SHORT + ["-ts_type", "basicsymplectic"]),
    ("rk", SHORT + ["-ts_type", "rk", "-ts_max_time", "0.01"]),
    ("alpha2", SHORT + ["-ts_type", "alpha2", "-ts_dt", "5e-3"]),
    ("beuler", SHORT + ["-ts_type", "beuler", "-ts_dt", "5e-3"]),
    ("crank-nicolson", SHORT + ["-ts_type", "theta", "-ts_theta_theta", "0.5", "-ts_theta_endpoint", "-ts_dt", "5e-3"]),
    ("bdf", SHORT + ["-ts_type", "bdf", "-ts_dt", "5e-3"]),
    ("static", []),
    ("static-gamg", ["-linear_solver", "gamg"]),
    ("static-cell-multigrid", ["-linear_solver", "cell_multigrid"]),
    ("alpha2-gamg", SHORT + ["-ts_type", "alpha2", "-ts_dt", "5e-3", "-linear_solver", "gamg"]),
]
RESTARTS = [("verlet", ["-ts_type", "verlet"]), ("implicit_volume", []), ("alpha2", ["-ts_type", "alpha2", "-ts_dt", "5e-3"]),
            ("bdf", ["-ts_type", "bdf", "-ts_dt", "5e-3"])]


def main():
    mpiexec, mss, workdir, scene, static_scene = sys.argv[1:6]
    shutil.rmtree(workdir, ignore_errors=True)  # checkpoints of an earlier run would be restarted from
    failures = 0
    for name, options in CONFIGURATIONS:
        for ranks in (1, 2, 3, 4):
            scene_file = static_scene if name.startswith("static") else scene
            first, second = (os.path.join(workdir, "%s-np%d-%s" % (name, ranks, run_name)) for run_name in "ab")
            run(mpiexec, mss, ranks, scene_file, first, options)
            run(mpiexec, mss, ranks, scene_file, second, options)
            same, dx, dv = compare_final(first, second)
            failures += not same
            print("%-24s %d ranks, repeated run bitwise: %s (positions %.1e, velocities %.1e)" % (
                name, ranks, "ok" if same else "FAILED", dx, dv))
    for name, options in RESTARTS:
        for ranks in (2, 3, 4):
            continuous = os.path.join(workdir, "restart-%s-np%d-continuous" % (name, ranks))
            resumed = os.path.join(workdir, "restart-%s-np%d-resumed" % (name, ranks))
            run(mpiexec, mss, ranks, scene, continuous, options)
            restart(mpiexec, mss, ranks, os.path.join(continuous, checkpoints_in(continuous)[0]), resumed)
            same, dx, dv = compare_final(continuous, resumed)
            failures += not same
            print("%-24s %d ranks, restart bitwise: %s (positions %.1e, velocities %.1e)" % (
                name, ranks, "ok" if same else "FAILED", dx, dv))
    print("PASSED" if failures == 0 else "FAILED")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
