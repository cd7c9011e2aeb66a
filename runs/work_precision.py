#!/usr/bin/python3
"""Error against run time: work-precision sweeps of mss (and CalculiX) on the compression and beam scenes.

Static (model error): bonded 1 % compression at nu = 0.4999 and the cantilever under gravity at
nu = 0.3 (python/mss_tools/cases.py). mss at lattice resolutions --lattice on 1 and 2 ranks, and
CalculiX (C3D20R, NLGEOM) at FEM resolutions 1 .. --fem-levels; the error is the relative L2 of the
displacement field at the particles against the finest CalculiX solution, which is itself timed in
the same run (CalculiX's coarser levels give its cost at a given error).

Dynamic (time-integration error): the beam released under gravity (20x4x4 cells, t = 0.1 s, about
2/3 of the first bending period) and the compression block pressed by a plate ramped over 0.1 s
(10^3 cells, nu = 0.4999, t = 0.2 s). Velocity Verlet at fractions of the estimated stable step;
generalized-alpha, BDF2 and backward Euler at t/N; BDF with TSAdapt at several tolerances. The error
is the relative L2 of the displacement at the final time against RK4 at a quarter of the stable
step (same lattice), i.e. the time-integration error alone. implicit_volume at the same fractions
of its own estimated stable step (the springs' bound). The coarsest Verlet run and generalized-alpha at t/100 are repeated on 2 ranks.

Writes <out>/work_precision.csv and <out>/work_precision.png (error against wall time, log-log,
one line per method).

    /usr/bin/python3 runs/work_precision.py build/mss [--out output/work_precision] [--quick] [--dynamic-only]
"""
import csv
import json
import math
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from mss_tools import calculix  # noqa: E402
from mss_tools import cases  # noqa: E402

MPIEXEC = "mpiexec --quiet --oversubscribe" + (" --allow-run-as-root" if os.geteuid() == 0 else "")
FIELDS = ["study", "scene", "method", "solver", "resolution", "ranks", "parameter", "steps", "wall_seconds",
          "error", "status"]


def run_mss(mss, options, directory, ranks):
    """summary.json, final positions in natural order (None when the run failed), wall time."""
    result, wall = cases.launch(mss, options, directory, ranks, MPIEXEC if ranks > 1 else "")
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    position = None
    if result.returncode == 0:
        with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
            order = np.argsort(f["particle_id"][:])
            position = f["position"][:][order]
    return summary, position, wall


def relative_l2(position, reference, rest):
    return float(np.linalg.norm(position - reference) / np.linalg.norm(reference - rest))


def static_study(arguments, rows):
    for case in (cases.compression(0.01, 0.4999), cases.beam(0.3)):
        fem = {}
        for level in range(1, arguments.fem_levels + 1):
            fem[level] = calculix.run(case, case.fem_elements(level),
                                      os.path.join(arguments.out, "ccx", case.name, str(level)),
                                      increments=case.load_steps, threads=2)
        reference = fem[arguments.fem_levels]
        for level, field in fem.items():
            error = cases.fem_difference(case, field, reference)["field_l2_error"] if level < arguments.fem_levels \
                else ""
            rows.append(dict(study="static", scene=case.name, method="CalculiX C3D20R", solver="ccx (2 threads)",
                             resolution=level, ranks=1, parameter="", steps=case.load_steps,
                             wall_seconds=field.wall_seconds, error=error, status="ok"))
        for ranks in (1, 2):
            for r in arguments.lattice:
                directory = os.path.join(arguments.out, "mss", case.name, "%d-%d" % (r, ranks))
                result = cases.run_mss(arguments.mss, case, r, directory, ranks=ranks,
                                       mpiexec=MPIEXEC if ranks > 1 else "")
                error = cases.metrics(case, result, reference)["field_l2_error"]
                rows.append(dict(study="static", scene=case.name, method="mss static (Newton, MUMPS)",
                                 solver="mss", resolution=r, ranks=ranks, parameter="", steps=case.load_steps,
                                 wall_seconds=result.wall_seconds, error=error, status="ok"))
        print("static %s done" % case.name, file=sys.stderr, flush=True)


DYNAMIC_SCENES = {
    "beam_dynamic": (cases.mss_options(cases.beam(0.3), 2)[2:] + ["-problem", "dynamic"], 0.1),
    "compression_dynamic": (cases.mss_options(cases.compression(0.01, 0.4999), 2)[2:] +
                            ["-problem", "dynamic", "-bc_z1_ramp", "0.1"], 0.2),
}


def dynamic_study(arguments, rows):
    for scene, (options, end) in DYNAMIC_SCENES.items():
        work = os.path.join(arguments.out, "dynamic", scene)
        base = options + ["-ts_max_time", repr(end)]
        probe, rest, _ = run_mss(arguments.mss, base + ["-ts_type", "verlet", "-ts_max_steps", "0"], work, 1)
        stable = probe["stable_dt"]
        steps = math.ceil(end / (0.25 * stable))
        _, reference, wall = run_mss(arguments.mss, base + ["-ts_type", "rk", "-ts_rk_type", "4", "-ts_dt",
                                                            repr(end / steps)], work, 1)
        rows.append(dict(study="dynamic", scene=scene, method="reference RK4", solver="mss", resolution=2, ranks=1,
                         parameter=end / steps, steps=steps, wall_seconds=wall, error="", status="ok"))
        plans = []
        for fraction in arguments.verlet_fractions:
            n = math.ceil(end / (fraction * stable))
            plans.append(("velocity Verlet", ["-ts_type", "basicsymplectic", "-ts_dt", repr(end / n)], end / n))
        iv_probe, _, _ = run_mss(arguments.mss, base + ["-ts_type", "implicit_volume", "-ts_max_steps", "0"], work, 1)
        for fraction in arguments.verlet_fractions:
            n = math.ceil(end / (fraction * iv_probe["stable_dt"]))
            plans.append(("implicit_volume", ["-ts_type", "implicit_volume", "-ts_dt", repr(end / n)], end / n))
        for method, flags in (("generalized-alpha", ["-ts_type", "alpha2"]),
                              ("BDF2", ["-ts_type", "bdf", "-ts_bdf_order", "2", "-ts_adapt_type", "none"]),
                              ("backward Euler", ["-ts_type", "beuler"])):
            for n in arguments.implicit_steps:
                plans.append((method, flags + ["-ts_dt", repr(end / n)], end / n))
        for tolerance in arguments.tolerances:
            plans.append(("BDF2 adaptive", ["-ts_type", "bdf", "-ts_bdf_order", "2", "-ts_adapt_type", "basic",
                                             "-ts_rtol", repr(tolerance), "-ts_atol", repr(tolerance * 1e-3),
                                             "-ts_dt", repr(end / 50)], tolerance))
        first_iv = next(parameter for method, _, parameter in plans if method == "implicit_volume")
        two_ranks = {("velocity Verlet", plans[0][2]), ("implicit_volume", first_iv), ("generalized-alpha", end / 100)}
        for method, flags, parameter in plans:
            for ranks in (1, 2) if (method, parameter) in two_ranks else (1,):
                summary, position, wall = run_mss(arguments.mss, base + flags, work, ranks)
                error = relative_l2(position, reference, rest) if position is not None else ""
                rows.append(dict(study="dynamic", scene=scene, method=method, solver="mss", resolution=2,
                                 ranks=ranks, parameter=parameter, steps=summary["steps"], wall_seconds=wall,
                                 error=error, status=summary["status"]))
        print("dynamic %s done" % scene, file=sys.stderr, flush=True)


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = [("static", "compression_1%_nu0.4999"), ("static", "beam_nu0.3"), ("dynamic", "compression_dynamic"),
              ("dynamic", "beam_dynamic")]
    figure, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    for axis, (study, scene) in zip(axes.ravel(), panels):
        chosen = [r for r in rows if r["study"] == study and r["scene"] == scene and r["error"] != ""]
        lines = sorted({(r["method"], r["ranks"]) for r in chosen})
        for method, ranks in lines:
            points = sorted((r["wall_seconds"], r["error"]) for r in chosen
                            if r["method"] == method and r["ranks"] == ranks)
            if points:
                axis.loglog(*zip(*points), "o-" if ranks == 1 else "s--",
                            label="%s, %d rank%s" % (method, ranks, "s" if ranks > 1 else ""))
        axis.set_title("%s: %s" % (study, scene), fontsize=10)
        axis.set_xlabel("wall time (s)")
        axis.set_ylabel("relative L2 error of u (%s)" % ("vs finest CalculiX" if study == "static"
                                                         else "vs RK4 reference"))
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def main():
    parser = cases.study_parser(__doc__, "output/work_precision")
    parser.add_argument("--quick", action="store_true", help="fewer points (a smoke run of the driver)")
    parser.add_argument("--dynamic-only", action="store_true", help="leave out the static study (and CalculiX)")
    arguments = parser.parse_args()
    arguments.lattice = [1, 2] if arguments.quick else [1, 2, 4]
    arguments.fem_levels = 2 if arguments.quick else 3
    arguments.verlet_fractions = [0.9, 0.3] if arguments.quick else [0.9, 0.45, 0.225, 0.1125]
    arguments.implicit_steps = [25, 100] if arguments.quick else [25, 50, 100, 200]
    arguments.tolerances = [1e-3] if arguments.quick else [1e-2, 1e-3, 1e-4]
    os.makedirs(arguments.out, exist_ok=True)
    rows = []
    dynamic_study(arguments, rows)
    if not arguments.dynamic_only:
        static_study(arguments, rows)
    with open(os.path.join(arguments.out, "work_precision.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, os.path.join(arguments.out, "work_precision.png"))
    print("| study | scene | method | ranks | resolution | parameter | steps | wall (s) | error |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %s | %s | %d | %s | %s | %s | %.3f | %s |" % (
            r["study"], r["scene"], r["method"], r["ranks"], r["resolution"],
            "%.3g" % r["parameter"] if r["parameter"] != "" else "-", r["steps"], r["wall_seconds"],
            "%.2e" % r["error"] if r["error"] != "" else r["status"]))
    print("wrote %s" % os.path.join(arguments.out, "work_precision.csv"), file=sys.stderr)


if __name__ == "__main__":
    main()
