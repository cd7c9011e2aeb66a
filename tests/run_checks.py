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
  run_checks.py paraview-frames MPIEXEC MSS WORKDIR SCENE
      frames.xdmf opens in ParaView (pvpython) and matches the run's own records.
  run_checks.py bad-input MPIEXEC MSS WORKDIR SCENE
      bad input exits non-zero with one clear line on stderr and leaves earlier output untouched.

MPIEXEC is the launcher with its flags as one string, e.g. "mpiexec --oversubscribe".
"""
import json
import os
import shlex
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


def main():
    check, mpiexec, mss, workdir, scene = sys.argv[1:6]
    options = sys.argv[6:]
    os.makedirs(workdir, exist_ok=True)
    if check == "rank-independence":
        failures = rank_independence(mpiexec, mss, workdir, scene, options)
    elif check == "damped-settling":
        failures = damped_settling(mpiexec, mss, workdir, scene)
    elif check == "paraview-frames":
        failures = paraview_frames(mpiexec, mss, workdir, scene)
    elif check == "mask":
        failures = mask(mpiexec, mss, workdir, scene)
    elif check == "bad-input":
        failures = bad_input(mpiexec, mss, workdir, scene)
    else:
        sys.exit("unknown check " + check)
    print("PASSED" if failures == 0 else "FAILED")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
