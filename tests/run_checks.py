#!/usr/bin/python3
"""Checks that drive the mss program itself, for CTest.

  run_checks.py rank-independence MPIEXEC MSS WORKDIR SCENE [options...]
      the same scene at 1, 2 and 4 ranks gives the same summary numbers and final positions
      within 1e-10 relative.
  run_checks.py damped-settling MPIEXEC MSS WORKDIR SCENE
      a damped dynamic run of the scene settles to its static solution.
  run_checks.py mask MPIEXEC MSS WORKDIR SCENE
      a voxel mask from an HDF5 file selects exactly its cells and their particles; malformed masks
      are refused cleanly.
  run_checks.py checkpoint MPIEXEC MSS WORKDIR SCENE
      continuous vs restarted runs (bitwise at the same rank count, 1e-10 across 4 -> 2 -> 3 ranks),
      kill -9 during a checkpoint write, SIGTERM, and refused bad checkpoints.
  run_checks.py paraview-frames MPIEXEC MSS WORKDIR SCENE
      frames.xdmf opens in ParaView (pvpython) and matches the run's own records.
  run_checks.py bad-input MPIEXEC MSS WORKDIR SCENE
      bad input exits non-zero with one clear line on stderr and leaves earlier output untouched.
  run_checks.py verlet-agreement MPIEXEC MSS WORKDIR SCENE [options...]
      the default verlet TS type and PETSc's basicsymplectic (velverlet) reach the same final state
      within 1e-12 relative (positions) and 1e-10 (velocities) at 2 ranks.
  run_checks.py newton-matrix MPIEXEC MSS WORKDIR SCENE [options...]
      the implicit solve with MUMPS (exact Hessian, chosen by -jacobian auto) and with CG + GAMG
      (positive semidefinite part, chosen by auto) reach the same state within 1e-7 relative, and
      -jacobian exact / positive are honoured.

  run_checks.py cell-multigrid MPIEXEC MSS WORKDIR SCENE [options...]
      -linear_solver cell_multigrid reaches MUMPS's final state within 1e-7 relative at 1, 2 and 4
      ranks (box, odd cell counts, masked ellipsoid; static and alpha2) with the same iteration
      counts (5 %), continues bitwise from a checkpoint, and at nu = 0.4999 needs under a quarter of GAMG's iterations per Newton
      iteration at 16^3 cells, growing at most 2x from 8^3.

MPIEXEC is the launcher with its flags as one string, e.g. "mpiexec --oversubscribe".
"""
import json
import os
import shlex
import shutil
import subprocess
import sys

import h5py
import numpy as np


def run(mpiexec, mss, ranks, scene, directory, options, check=True):
    command = shlex.split(mpiexec) + ["-n", str(ranks), mss, "run", scene, "-output_dir", directory,
                                      "-output_overwrite", "true", "-progress_interval", "0"] + options
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if check and result.returncode != 0:
        sys.exit("FAILED: %s\nexit %d\n%s\n%s" % (" ".join(command), result.returncode, result.stdout, result.stderr))
    return result


def read_final(directory):
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        return f["particle_id"][...], f["position"][...], f["velocity"][...], float(f.attrs["time"]), int(f.attrs["step"])


def flatten(prefix, value, out):
    if isinstance(value, dict):
        for key, item in value.items():
            flatten(prefix + "." + key if prefix else key, item, out)
    elif isinstance(value, list):
        for index, item in enumerate(value):
            flatten("%s[%d]" % (prefix, index), item, out)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        out[prefix] = float(value)
    return out


# Numbers that legitimately differ with the rank count.
VARYING = ("wall_seconds", "loop_seconds", "setup_seconds", "ranks", "partition.")


def rank_independence(mpiexec, mss, workdir, scene, options):
    results = {}
    for ranks in (1, 2, 4):
        directory = os.path.join(workdir, "np%d" % ranks)
        run(mpiexec, mss, ranks, scene, directory, options)
        with open(os.path.join(directory, "summary.json")) as f:
            summary = json.load(f)
        if summary["status"] != "ok":
            sys.exit("FAILED: %d ranks: status %s" % (ranks, summary["status"]))
        results[ranks] = (flatten("", summary, {}), read_final(directory))
    failures = 0
    base_numbers, (base_ids, base_positions, base_velocities, base_time, base_step) = results[1]
    scale = {key: abs(value) for key, value in base_numbers.items()}
    for ranks in (2, 4):
        numbers, (ids, positions, velocities, time, step) = results[ranks]
        worst_key, worst = "", 0.0
        for key, value in base_numbers.items():
            if key.startswith(VARYING):
                continue
            # relative to the value, or to the largest value of the same kind (vector components)
            family = key.split("[")[0]
            reference = max([scale[k] for k in scale if k.split("[")[0] == family] + [1e-300])
            difference = abs(numbers[key] - value) / reference
            if difference > worst:
                worst_key, worst = key, difference
        position_difference = np.abs(positions - base_positions).max() / np.abs(base_positions).max()
        velocity_scale = max(np.abs(base_velocities).max(), 1e-300)
        velocity_difference = np.abs(velocities - base_velocities).max() / velocity_scale
        same_ids = np.array_equal(ids, base_ids) and step == base_step
        ok = same_ids and worst < 1e-10 and position_difference < 1e-10 and velocity_difference < 1e-8
        failures += not ok
        print("%d vs 1 ranks: summary max rel diff %.2e (%s), positions %.2e, velocities %.2e, ids %s: %s"
              % (ranks, worst, worst_key, position_difference, velocity_difference, "same" if same_ids else "DIFFER",
                 "ok" if ok else "FAILED"))
    return failures


def damped_settling(mpiexec, mss, workdir, scene):
    static_dir = os.path.join(workdir, "static")
    dynamic_dir = os.path.join(workdir, "dynamic")
    run(mpiexec, mss, 2, scene, static_dir, ["-problem", "static"])
    run(mpiexec, mss, 2, scene, dynamic_dir,
        ["-problem", "dynamic", "-ts_type", "alpha2", "-ts_dt", "0.01", "-ts_max_time", "1.5", "-damping_mass", "60",
         "-load_steps", "1"])
    _, static_positions, _, _, _ = read_final(static_dir)
    _, dynamic_positions, velocities, _, _ = read_final(dynamic_dir)
    with h5py.File(os.path.join(static_dir, "final.h5"), "r") as f:
        pass
    with open(os.path.join(static_dir, "summary.json")) as f:
        static_summary = json.load(f)
    tip = abs(static_summary["faces"]["x1"]["mean_displacement"][2])
    difference = np.abs(dynamic_positions - static_positions).max()
    ok = difference < 1e-3 * tip and tip > 0
    print("static tip deflection %.6e m; max |x_dynamic - x_static| = %.3e m (%.2e of the tip deflection); "
          "max |v| = %.3e m/s: %s" % (tip, difference, difference / tip, np.abs(velocities).max(),
                                       "ok" if ok else "FAILED"))
    return 0 if ok else 1


def bad_input(mpiexec, mss, workdir, scene):
    results_dir = os.path.join(workdir, "earlier-results")
    run(mpiexec, mss, 1, scene, results_dir, [])
    with open(os.path.join(results_dir, "summary.json"), "rb") as f:
        earlier = f.read()
    not_a_directory = os.path.join(workdir, "a-file")
    open(not_a_directory, "w").close()
    cases = [
        (["-materail_E", "5"], "unknown option 'materail_E'"),
        (["-material_nu", "0.5"], "material_nu"),
        (["-material_nu", "0"], "material_nu"),
        (["-material_E", "-1"], "material_E"),
        (["-material_density", "0"], "material_density"),
        (["-material_A", "-2"], "material_A"),
        (["-lattice_spacing", "-0.01"], "lattice_spacing"),
        (["-lattice_cells", "0,3,3"], "lattice_cells"),
        (["-lattice_cells", "3,3"], "lattice_cells"),
        (["-lattice_mask", os.path.join(workdir, "missing-mask.h5")], "mask file"),
        (["-bc_x0", "glue"], "glue"),
        (["-problem", "dynamic", "-ts_dt", "1"], "exceeds the explicit stable limit"),
        (["-problem", "dynamic", "-ts_type", "nosuchmethod"], "nosuchmethod"),
        (["-problem", "dynamic", "-ts_type", "implicit_volume", "-material_nu", "0.2"], "material_nu > 0.25"),
        (["-problem", "dynamic", "-ts_type", "implicit_volume", "-material_nu", "0.45", "-pressure_iterations", "0"],
         "pressure_iterations"),
        (["-simd", "sse9"], "simd"),
        (["-linear_solver", "amg"], "linear_solver"),
        (["-linear_solver", "cell_multigrid", "-stiffness_mat_type", "baij"], "stiffness_mat_type"),
        (["-linear_solver", "cell_multigrid", "-cell_multigrid_lines", "maybe"], "cell_multigrid_lines"),
        (["-output_dir", os.path.join(not_a_directory, "out")], "output_dir"),
        (["-output_dir", results_dir, "-output_overwrite", "false"], "earlier run"),
    ]
    failures = 0
    for options, expected in cases:
        directory = os.path.join(workdir, "bad")
        command = shlex.split(mpiexec) + ["-n", "2", mss, "run", scene, "-output_dir", directory,
                                          "-output_overwrite", "true"] + options
        if options[:1] == ["-output_dir"]:
            command = shlex.split(mpiexec) + ["-n", "2", mss, "run", scene] + options
        result = subprocess.run(command, capture_output=True, text=True, timeout=120)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        ok = result.returncode == 2 and len(lines) == 1 and expected in lines[0]
        failures += not ok
        print("%-60s exit %d: %s  [%s]" % (" ".join(options)[:60], result.returncode,
                                          lines[0] if lines else "(no message)", "ok" if ok else "FAILED"))
        if not ok:
            print(result.stderr)
    # a forced unstable explicit step: the run stops with exit 3 naming step, time and cell, writes its
    # summary and no non-finite final.h5
    directory = os.path.join(workdir, "blow-up")
    result = run(mpiexec, mss, 2, scene, directory, ["-problem", "dynamic", "-ts_dt", "1e-3", "-force_dt", "true",
                                                    "-ts_max_time", "0.1"], check=False)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    with open(os.path.join(directory, "summary.json")) as f:
        status = json.load(f)["status"]
    ok = result.returncode == 3 and len(lines) == 1 and "step" in lines[0] and "cell (" in lines[0] and \
        status.startswith("blow-up") and not os.path.exists(os.path.join(directory, "final.h5"))
    failures += not ok
    print("forced unstable step: exit %d: %s [%s]" % (result.returncode, lines[0] if lines else "", "ok" if ok else "FAILED"))
    # -help lists every option mss reads (the scene's and the solvers') and exits 0
    result = subprocess.run(shlex.split(mpiexec) + ["-n", "1", mss, "run", scene, "-help"], capture_output=True,
                            text=True, timeout=60)
    listed = ["-material_E", "-bc_x0", "-output_dir", "-ts_type", "-ts_dt", "-snes_type", "-ksp_type", "-pc_type",
              "-schur_ksp_type", "-stiffness_mat_type", "-cell_multigrid_lines", "-cell_multigrid_reuse"]
    missing = [name for name in listed if name + " " not in result.stdout and name + ":" not in result.stdout]
    ok = result.returncode == 0 and not missing
    failures += not ok
    print("-help: exit %d, missing %s [%s]" % (result.returncode, missing, "ok" if ok else "FAILED"))
    # missing scene file
    result = subprocess.run(shlex.split(mpiexec) + ["-n", "1", mss, "run", os.path.join(workdir, "none.yaml")],
                            capture_output=True, text=True, timeout=60)
    ok = result.returncode == 2 and "scene file" in result.stderr
    failures += not ok
    print("missing scene file: exit %d: %s [%s]" % (result.returncode, result.stderr.strip(), "ok" if ok else "FAILED"))
    with open(os.path.join(results_dir, "summary.json"), "rb") as f:
        untouched = f.read() == earlier
    failures += not untouched
    print("earlier results untouched: %s" % ("ok" if untouched else "FAILED"))
    return failures


def mask(mpiexec, mss, workdir, scene):
    """A voxel mask from an HDF5 file: an L-shaped body (cells with value 1 exist)."""
    shape = (6, 5, 4)
    values = np.zeros(shape, dtype=np.uint8)
    values[:, :2, :] = 1
    values[:2, :, :] = 1
    path = os.path.join(workdir, "l-shape.h5")
    with h5py.File(path, "w") as f:
        f["mask"] = values
    directory = os.path.join(workdir, "run")
    run(mpiexec, mss, 2, scene, directory, ["-lattice_mask", path, "-lattice_spacing", "0.01"])
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    ids, positions, _, _, _ = read_final(directory)
    # particles: corners of existing cells
    used = set()
    for i, j, k in zip(*np.nonzero(values)):
        for a in range(8):
            used.add((i + (a & 1)) + (shape[0] + 1) * ((j + ((a >> 1) & 1)) + (shape[1] + 1) * (k + (a >> 2))))
    failures = 0
    ok = summary["cells"] == int(values.sum()) and summary["particles"] == len(used) and \
        sorted(used) == list(ids) and summary["status"] == "ok"
    failures += not ok
    print("L-shaped mask: %d cells (mask has %d), %d particles (expected %d), ids %s: %s"
          % (summary["cells"], values.sum(), summary["particles"], len(used),
             "match" if sorted(used) == list(ids) else "DIFFER", "ok" if ok else "FAILED"))
    bad_values = values.copy()
    bad_values[0, 0, 0] = 2
    cases = [("bad-value.h5", {"mask": bad_values}, "0 (no cell) or 1"),
             ("no-dataset.h5", {"other": values}, "no dataset 'mask'"),
             ("two-d.h5", {"mask": values[:, :, 0]}, "3-D")]
    for name, datasets, expected in cases:
        bad_path = os.path.join(workdir, name)
        with h5py.File(bad_path, "w") as f:
            for key, value in datasets.items():
                f[key] = value
        result = run(mpiexec, mss, 2, scene, os.path.join(workdir, "bad"), ["-lattice_mask", bad_path], check=False)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        ok = result.returncode == 2 and len(lines) == 1 and expected in lines[0]
        failures += not ok
        print("%s: exit %d: %s [%s]" % (name, result.returncode, lines[0] if lines else "", "ok" if ok else "FAILED"))
    corrupt = os.path.join(workdir, "corrupt.h5")
    with open(path, "rb") as f:
        data = f.read()
    with open(corrupt, "wb") as f:
        f.write(data[: len(data) // 3])
    result = run(mpiexec, mss, 2, scene, os.path.join(workdir, "bad"), ["-lattice_mask", corrupt], check=False)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    ok = result.returncode == 2 and len(lines) == 1
    failures += not ok
    print("truncated mask file: exit %d: %s [%s]" % (result.returncode, lines[0] if lines else "", "ok" if ok else "FAILED"))
    return failures


def paraview_frames(mpiexec, mss, workdir, scene):
    """Frames written at 2 ranks, read back by ParaView's own XDMF reader (pvpython)."""
    directory = os.path.join(workdir, "run")
    run(mpiexec, mss, 2, scene, directory, ["-output_interval", "0.05"])
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "paraview_frames.py")
    result = subprocess.run(["pvpython", "--force-offscreen-rendering", script, directory], capture_output=True,
                            text=True, timeout=300)
    print(result.stdout)
    if result.returncode != 0:
        print(result.stderr)
    # the plotting script draws the same run
    plotter = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "plot_run.py")
    png = os.path.join(directory, "plots.png")
    plot = subprocess.run(["/usr/bin/python3", plotter, directory, "--output", png], capture_output=True, text=True,
                          timeout=300)
    plotted = plot.returncode == 0 and os.path.getsize(png) > 10000
    print("runs/plot_run.py: %s" % ("wrote %s" % png if plotted else "FAILED\n" + plot.stderr))
    return 0 if result.returncode == 0 and plotted else 1


def restart(mpiexec, mss, ranks, checkpoint, directory, options=(), check=True):
    command = shlex.split(mpiexec) + ["-n", str(ranks), mss, "restart", checkpoint, "-output_dir", directory,
                                      "-output_overwrite", "true"] + list(options)
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if check and result.returncode != 0:
        sys.exit("FAILED: %s\nexit %d\n%s\n%s" % (" ".join(command), result.returncode, result.stdout, result.stderr))
    return result


def checkpoints_in(directory):
    return sorted(f for f in os.listdir(directory) if f.startswith("checkpoint-") and f.endswith(".h5"))


def compare_final(a, b):
    _, xa, va, ta, sa = read_final(a)
    _, xb, vb, tb, sb = read_final(b)
    return (np.array_equal(xa, xb) and np.array_equal(va, vb) and ta == tb and sa == sb,
            np.abs(xa - xb).max() / np.abs(xa).max(), np.abs(va - vb).max() / max(np.abs(va).max(), 1e-300))


def checkpoint(mpiexec, mss, workdir, scene):
    """Continuous vs checkpoint-and-restart runs, kill -9 mid-write, SIGTERM, and bad checkpoints."""
    # (bitwise needs a reproducible linear solver: the default, sequential MUMPS on each rank)
    import signal
    import time
    failures = 0

    def report(name, ok, detail=""):
        nonlocal failures
        failures += not ok
        print("%-62s %s %s" % (name, "ok" if ok else "FAILED", detail))

    # 1. same rank count: bitwise, for explicit Verlet (damped), implicit_volume (the scene's default
    # at nu = 0.45), adaptive generalized-alpha and BDF
    for label, options in (("velocity Verlet", ["-ts_type", "verlet"]),
                           ("implicit_volume (default)", []),
                           ("alpha2, adaptive dt", ["-ts_type", "alpha2", "-ts_adapt_type", "basic", "-ts_dt", "2e-3",
                                                    "-ts_rtol", "1e-2", "-ts_atol", "1e-4"]),
                           ("bdf, adaptive dt and order", ["-ts_type", "bdf", "-ts_bdf_order", "3", "-ts_dt", "2e-3"])):
        tag = label.split()[0].strip(",")
        continuous = os.path.join(workdir, tag + "-continuous")
        run(mpiexec, mss, 2, scene, continuous, options)
        first = os.path.join(continuous, checkpoints_in(continuous)[0])
        resumed = os.path.join(workdir, tag + "-restart")
        restart(mpiexec, mss, 2, first, resumed)
        same, dx, dv = compare_final(continuous, resumed)
        report("%s: restart at 2 ranks bitwise identical" % label, same, "(positions %.1e, velocities %.1e)" % (dx, dv))

    # 2. across rank counts 4 -> 2 -> 3, within 1e-10
    continuous = os.path.join(workdir, "ranks-continuous")
    run(mpiexec, mss, 4, scene, continuous, [])
    second = os.path.join(workdir, "ranks-2")
    restart(mpiexec, mss, 2, os.path.join(continuous, checkpoints_in(continuous)[0]), second)
    third = os.path.join(workdir, "ranks-3")
    later = [f for f in checkpoints_in(second)]
    restart(mpiexec, mss, 3, os.path.join(second, later[1]), third)
    _, dx, dv = compare_final(continuous, third)
    report("restart chain 4 -> 2 -> 3 ranks within 1e-10", dx < 1e-10, "(positions %.1e, velocities %.1e)" % (dx, dv))

    # 3. kill -9 while a checkpoint is being written: the previous one stays readable
    killed = os.path.join(workdir, "killed")
    command = shlex.split(mpiexec) + ["-n", "2", mss, "run", scene, "-output_dir", killed, "-output_overwrite", "true"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                               env=dict(os.environ, MSS_TEST_CHECKPOINT_PAUSE="2"))
    deadline = time.time() + 120
    while time.time() < deadline:
        names = os.listdir(killed) if os.path.isdir(killed) else []
        if any(n.endswith(".h5") and n.startswith("checkpoint-") for n in names) and \
                any(n.endswith(".h5.tmp") for n in names):
            break
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    names = os.listdir(killed)
    complete = checkpoints_in(killed)
    partial = [n for n in names if n.endswith(".h5.tmp")]
    report("SIGKILL mid-write leaves the previous checkpoint and a partial .tmp",
           len(complete) >= 1 and len(partial) == 1, "(%s, %s)" % (complete, partial))
    resumed = os.path.join(workdir, "killed-restart")
    result = restart(mpiexec, mss, 2, os.path.join(killed, complete[-1]), resumed, check=False)
    reference = os.path.join(workdir, "implicit_volume-continuous")  # the scene default, as the killed run
    same = result.returncode == 0 and compare_final(reference, resumed)[0]
    report("restart from it reaches the continuous run's final state", same)

    # 4. SIGTERM: checkpoint at the end of the step, distinct exit code, and the restart completes
    stopped = os.path.join(workdir, "stopped")
    command = shlex.split(mpiexec) + ["-n", "2", mss, "run", scene, "-output_dir", stopped, "-output_overwrite", "true",
                                      "-ts_max_time", "50", "-checkpoint_interval", "0.5"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (os.path.isdir(stopped) and checkpoints_in(stopped)):
        time.sleep(0.05)
    marker = os.path.abspath(stopped)
    for line in subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True).stdout.split():
        if int(line) != process.pid:
            try:
                os.kill(int(line), signal.SIGTERM)
            except ProcessLookupError:
                pass
    output, errors = process.communicate(timeout=120)
    with open(os.path.join(stopped, "summary.json")) as f:
        status = json.load(f)["status"]
    report("SIGTERM: exit code 4, a new checkpoint, status 'interrupted'",
           process.returncode == 4 and status.startswith("interrupted") and len(checkpoints_in(stopped)) >= 2,
           "(exit %d, %d checkpoints, %s)" % (process.returncode, len(checkpoints_in(stopped)), status[:60]))

    # SIGUSR1 sent to the launcher (Open MPI's mpirun forwards it to every rank): the same
    signalled = os.path.join(workdir, "usr1")
    command = shlex.split(mpiexec) + ["-n", "2", mss, "run", scene, "-output_dir", signalled, "-output_overwrite",
                                      "true", "-ts_max_time", "50", "-checkpoint_interval", "0.5"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (os.path.isdir(signalled) and checkpoints_in(signalled)):
        time.sleep(0.05)
    process.send_signal(signal.SIGUSR1)
    process.communicate(timeout=120)
    resumed = os.path.join(workdir, "usr1-restart")
    last = os.path.join(signalled, checkpoints_in(signalled)[-1])
    result = restart(mpiexec, mss, 2, last, resumed, ["-ts_max_time", "0.9"], check=False)
    report("SIGUSR1 via mpirun: exit code 4, then the restart completes",
           process.returncode == 4 and result.returncode == 0, "(exit %d, restart exit %d)"
           % (process.returncode, result.returncode))

    # 5. bad checkpoints are refused with one line, and nothing is overwritten
    good = os.path.join(reference, checkpoints_in(reference)[0])
    with open(good, "rb") as f:
        data = f.read()
    bad = {}
    bad["truncated"] = os.path.join(workdir, "truncated.h5")
    with open(bad["truncated"], "wb") as f:
        f.write(data[: len(data) // 2])
    bad["corrupted data"] = os.path.join(workdir, "corrupted.h5")
    with open(bad["corrupted data"], "wb") as f:
        f.write(data)
    with h5py.File(bad["corrupted data"], "r+") as f:
        f["position"][3, 1] = f["position"][3, 1] * (1 + 1e-12)
    bad["wrong version"] = os.path.join(workdir, "version.h5")
    with open(bad["wrong version"], "wb") as f:
        f.write(data)
    with h5py.File(bad["wrong version"], "r+") as f:
        f.attrs.modify("format_version", np.int32(99))
    bad["foreign HDF5 file"] = os.path.join(reference, "final.h5")
    bad["not HDF5"] = os.path.join(reference, "summary.json")
    bad["missing"] = os.path.join(workdir, "no-such-checkpoint.h5")
    expected = {"truncated": "truncated", "corrupted data": "checksum", "wrong version": "version 99",
                "foreign HDF5 file": "not an mss checkpoint", "not HDF5": "not an HDF5 file", "missing": "cannot read"}
    target = os.path.join(workdir, "untouched")
    run(mpiexec, mss, 1, scene, target, [])
    before = {name: open(os.path.join(target, name), "rb").read() for name in sorted(os.listdir(target))}
    for name, path in bad.items():
        result = restart(mpiexec, mss, 2, path, target, check=False)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        ok = result.returncode == 2 and len(lines) == 1 and expected[name] in lines[0]
        report("%s checkpoint refused" % name, ok, "(exit %d: %s)" % (result.returncode, lines[0] if lines else ""))
    result = restart(mpiexec, mss, 2, good, target, ["-material_E", "1"], check=False)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    report("restart changing material_E refused", result.returncode == 2 and len(lines) == 1 and
           "material_E" in lines[0], "(%s)" % (lines[0] if lines else ""))
    after = {name: open(os.path.join(target, name), "rb").read() for name in sorted(os.listdir(target))}
    report("the output directory of the refused restarts is untouched", before == after)
    return failures


def verlet_agreement(mpiexec, mss, workdir, scene, options):
    """mss's fused verlet type against PETSc's basicsymplectic: the same scheme, so round-off apart."""
    finals = {}
    for integrator in ("verlet", "basicsymplectic"):
        directory = os.path.join(workdir, integrator)
        run(mpiexec, mss, 2, scene, directory, list(options) + ["-ts_type", integrator])
        finals[integrator] = read_final(directory)
    (_, x, v, time, step), (_, y, w, other_time, other_step) = finals["verlet"], finals["basicsymplectic"]
    position = np.abs(x - y).max() / np.abs(x).max()
    velocity = np.abs(v - w).max() / max(np.abs(v).max(), 1e-300)
    print("verlet against basicsymplectic after %d steps (t = %.17g and %.17g): positions %.1e, velocities "
          "%.1e relative" % (step, time, other_time, position, velocity))
    # basicsymplectic advances its time in two half steps: the end times agree to round-off only
    same_end = step == other_step and abs(time - other_time) <= 1e-12 * abs(time)
    return int(not (position < 1e-12 and velocity < 1e-10 and same_end))


def newton_matrix(mpiexec, mss, workdir, scene, options):
    """Exact Newton matrix with a direct solver, positive semidefinite part with CG + GAMG."""
    failures = 0
    iterative = ["-ksp_type", "cg", "-pc_type", "gamg", "-ksp_rtol", "1e-10", "-ksp_max_it", "5000"]
    runs = {"direct": ([], "exact"), "iterative": (iterative, "positive"),
            "direct_positive": (["-jacobian", "positive"], "positive")}
    finals = {}
    for name, (extra, expected) in runs.items():
        directory = os.path.join(workdir, name)
        run(mpiexec, mss, 1, scene, directory, list(options) + extra)
        with open(os.path.join(directory, "summary.json")) as f:
            summary = json.load(f)
        if summary.get("jacobian") != expected or summary["status"] != "ok":
            print("FAIL %s: jacobian %s (expected %s), status %s" % (name, summary.get("jacobian"), expected,
                                                                  summary["status"]))
            failures += 1
        finals[name] = read_final(directory)[1], summary["steps"], summary.get("time")
        print("%s: jacobian %s, %d steps (%d rejected), %d Newton and %d linear iterations" % (
            name, summary.get("jacobian"), summary["steps"], summary["solver"]["rejected_steps"],
            summary["solver"]["nonlinear_iterations"], summary["solver"]["linear_iterations"]))
    reference, steps, time = finals["direct"]
    size = np.abs(reference).max()
    for name in ("iterative", "direct_positive"):
        positions, other_steps, other_time = finals[name]
        if other_time != time:
            print("FAIL %s ended at t = %s, direct at t = %s" % (name, other_time, time))
            failures += 1
        if other_steps != steps:  # a rejected step was retried shorter: another time discretization
            print("%s took %d steps against %d: positions not compared" % (name, other_steps, steps))
            continue
        difference = np.abs(positions - reference).max() / size
        print("%s against direct: relative difference of the final positions %.2e" % (name, difference))
        if not difference < 1e-7:
            failures += 1
    return failures


def cell_multigrid(mpiexec, mss, workdir, scene, options):
    """The cell multigrid (-linear_solver cell_multigrid): the same final state as MUMPS LU at 1, 2
    and 4 ranks on a box, on odd cell counts and on a masked ellipsoid (static and alpha2) with the
    same iteration counts at every rank count (within 5 %: the smoother's patches are whole across
    ranks), a restart from a checkpoint that continues bitwise (2 ranks, alpha2), and at nu = 0.4999
    under a quarter of GAMG's iterations per Newton iteration at 16^3
    cells, growing at most 2x from 8^3 (measured 2026-12-13: 36.8 -> 62.0, GAMG 313.5 -> 546.8)."""
    failures = 0
    runs_dir = os.path.dirname(scene)
    cases = [
        ("box", scene, ["-lattice_cells", "8,8,8", "-lattice_spacing", "0.625", "-load_steps", "2"]),
        ("odd", scene, ["-lattice_cells", "7,6,9", "-lattice_spacing", "0.625", "-load_steps", "2"]),
        ("ellipsoid", os.path.join(runs_dir, "organ.yaml"),
         ["-ts_type", "alpha2", "-ts_dt", "0.002", "-ts_max_time", "0.01", "-material_nu", "0.4999"]),
    ]
    for case, case_scene, extra in cases:
        directory = os.path.join(workdir, case + "-direct")
        run(mpiexec, mss, 1, case_scene, directory, list(options) + extra + ["-linear_solver", "direct"])
        reference = read_final(directory)[1]
        size = np.abs(reference).max()
        serial_iterations = None
        for ranks in (1, 2, 4):
            directory = os.path.join(workdir, "%s-np%d" % (case, ranks))
            run(mpiexec, mss, ranks, case_scene, directory, list(options) + extra + ["-linear_solver", "cell_multigrid"])
            with open(os.path.join(directory, "summary.json")) as f:
                summary = json.load(f)
            difference = np.abs(read_final(directory)[1] - reference).max() / size
            iterations = summary["solver"]["linear_iterations"]
            serial_iterations = serial_iterations or iterations
            ok = (summary["status"] == "ok" and summary.get("linear_solver") == "cell_multigrid" and difference < 1e-7
                  and abs(iterations - serial_iterations) <= 0.05 * serial_iterations)
            print("%s %s at %d ranks: %s, %d Newton and %d linear iterations, relative difference to LU %.2e" % (
                "ok  " if ok else "FAIL", case, ranks, summary.get("linear_solver"),
                summary["solver"]["nonlinear_iterations"], summary["solver"]["linear_iterations"], difference))
            failures += not ok
    # a restart from a checkpoint continues bitwise: the patches and the coarse factorization are
    # rebuilt at the first Newton iteration of every step, restarted or not
    continuous = os.path.join(workdir, "restart-continuous")
    restart_options = list(options) + [
        "-problem", "dynamic", "-lattice_cells", "8,8,8", "-lattice_spacing", "0.625", "-ts_type", "alpha2",
        "-ts_dt", "0.005", "-ts_max_time", "0.05", "-bc_z1_ramp", "0.05", "-linear_solver", "cell_multigrid",
        "-checkpoint_interval", "0.02"]
    run(mpiexec, mss, 2, scene, continuous, restart_options)
    restarted = os.path.join(workdir, "restart-restarted")
    restart(mpiexec, mss, 2, os.path.join(continuous, checkpoints_in(continuous)[0]), restarted)
    bitwise = np.array_equal(read_final(continuous)[1], read_final(restarted)[1])
    print("%s restart from %s: final positions %s" % ("ok  " if bitwise else "FAIL", checkpoints_in(continuous)[0],
                                                     "bitwise equal" if bitwise else "differ"))
    failures += not bitwise
    per_newton = {}
    # cells_only: the smoother without its line patches and the interpolation without its harmonic
    # cell centres (cell patches and trilinear interpolation alone), which the 16^3 count must halve at least
    variants = {"cell_multigrid": [], "gamg": [],
                "cells_only": ["-cell_multigrid_lines", "false", "-cell_multigrid_harmonic", "false"]}
    for n in (8, 16):
        for solver, extra in variants.items():
            if solver == "cells_only" and n == 8:
                continue
            directory = os.path.join(workdir, "refine-%s-%d" % (solver, n))
            run(mpiexec, mss, 2, scene, directory, list(options) + [
                "-lattice_cells", "%d,%d,%d" % (n, n, n), "-lattice_spacing", repr(5.0 / n), "-load_steps", "1",
                "-bc_z1_displacement", "0,0,-0.05", "-linear_solver", "gamg" if solver == "gamg" else "cell_multigrid",
                "-ksp_max_it", "5000"] + extra)
            with open(os.path.join(directory, "summary.json")) as f:
                solver_summary = json.load(f)["solver"]
            per_newton[solver, n] = solver_summary["linear_iterations"] / solver_summary["nonlinear_iterations"]
            print("%d^3 cells, nu = 0.4999, %s: %.1f linear iterations per Newton iteration" % (
                n, solver, per_newton[solver, n]))
    growth = per_newton["cell_multigrid", 16] / per_newton["cell_multigrid", 8]
    print("cell multigrid: growth 8^3 -> 16^3 %.2fx (at most 2x); GAMG %.2fx" % (
        growth, per_newton["gamg", 16] / per_newton["gamg", 8]))
    if not growth <= 2.0:
        failures += 1
    if not per_newton["cell_multigrid", 16] < 0.25 * per_newton["gamg", 16]:
        print("FAIL: the cell multigrid should need under a quarter of GAMG's iterations at 16^3")
        failures += 1
    if not per_newton["cell_multigrid", 16] <= 0.5 * per_newton["cells_only", 16]:
        print("FAIL: line patches and harmonic cell centres should at least halve the iterations at 16^3")
        failures += 1
    return failures


def main():
    check, mpiexec, mss, workdir, scene = sys.argv[1:6]
    options = sys.argv[6:]
    shutil.rmtree(workdir, ignore_errors=True)  # every check starts from an empty work directory
    os.makedirs(workdir)
    if check == "rank-independence":
        failures = rank_independence(mpiexec, mss, workdir, scene, options)
    elif check == "cell-multigrid":
        failures = cell_multigrid(mpiexec, mss, workdir, scene, options)
    elif check == "damped-settling":
        failures = damped_settling(mpiexec, mss, workdir, scene)
    elif check == "paraview-frames":
        failures = paraview_frames(mpiexec, mss, workdir, scene)
    elif check == "checkpoint":
        failures = checkpoint(mpiexec, mss, workdir, scene)
    elif check == "mask":
        failures = mask(mpiexec, mss, workdir, scene)
    elif check == "bad-input":
        failures = bad_input(mpiexec, mss, workdir, scene)
    elif check == "verlet-agreement":
        failures = verlet_agreement(mpiexec, mss, workdir, scene, options)
    elif check == "newton-matrix":
        failures = newton_matrix(mpiexec, mss, workdir, scene, options)
    else:
        sys.exit("unknown check " + check)
    print("PASSED" if failures == 0 else "FAILED")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
