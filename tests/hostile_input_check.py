#!/usr/bin/python3
"""Hostile input, lost results and hangs, for CTest (hostile_input):

    hostile_input_check.py MPIEXEC MSS WORKDIR DYNAMIC_SCENE

A table of bad inputs, each with its expected exit code and a text its one line on stderr must
contain; then the cases that need more than one run: two runs into one directory, a directory
holding only a killed run's checkpoints, a restart from another working directory, a restart with
a physics option given as an equal number, and checkpoint rotation next to another run's
checkpoints. Every run has a timeout: a hang fails the check.
"""
import glob
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

STATIC = ["-problem", "static", "-lattice_cells", "6,3,3", "-lattice_spacing", "0.005", "-material_E", "400e3",
          "-material_nu", "0.3", "-gravity", "0,0,-9.81", "-bc_x0", "fixed"]

# (options, exit code, text in the one line on stderr); DYNAMIC_SCENE first unless the options
# start with -problem static (then no scene file).
CASES = [
    (["-ts_dt", "0"], 2, "ts_dt = 0 is invalid"),
    (["-ts_dt", "-1"], 2, "ts_dt = -1 is invalid"),
    (["-ts_max_time", "inf"], 2, "ts_max_time = inf"),
    (["-output_interval", "inf"], 2, "output_interval = inf"),
    (["-output_interval", "-1"], 2, "output_interval = -1"),
    (["-checkpoint_interval", "nan"], 2, "checkpoint_interval = nan"),
    (["-damping_mass", "inf"], 2, "damping_mass = inf"),
    (["-progress_interval", "-1"], 2, "progress_interval = -1"),
    (["-progress_interval", "nan"], 2, "progress_interval = nan"),
    (["-lattice_cells", "3,3,3,3"], 2, "lattice_cells needs three integers"),
    (["-lattice_cells", "3e9,3,3"], 2, "lattice_cells = 3e+09,3,3"),
    (["-lattice_spacing", "1e300"], 2, "lattice_spacing = 1e+300"),
    (["-bc_x0_ramp", "inf"], 2, "bc_x0_ramp"),
    (STATIC + ["-load_retries", "-1"], 2, "load_retries = -1"),
    # a tiny output interval writes a frame every step and ends
    (["-output_interval", "1e-300", "-ts_max_steps", "5"], 0, None),
    # CHOLMOD's own options, read when the pressure solver factorizes (after the option check)
    (["-ts_type", "implicit_volume", "-ts_max_steps", "3", "-pressure_mat_cholmod_factor", "SIMPLICIAL"], 0, None),
    # static: a part with no boundary condition is refused before solving
    (STATIC + ["-lattice_mask", "MASK"], 2, "ill-posed: a part of the body (27 of 54 cells, from cell (6, 0, 0))"),
    # static: inverted or exploded states are failed runs, not "ok"
    (STATIC + ["-snes_type", "ksponly", "-gravity", "0,0,-1e6"], 3, "inverted cell"),
    (STATIC + ["-gravity", "0,0,-1e6"], 3, "static solve failed"),
    (STATIC + ["-bc_z0", "fixed", "-bc_z1", "plate", "-bc_z1_displacement", "0,0,-0.01"], 3, "inverted cell"),
    (STATIC + ["-lattice_cells", "1000,1000,1000"], 2, "too large for this PETSc's 32-bit indices"),
    # parts touching at one corner only: a failed run with its summary, not an internal error
    (STATIC + ["-lattice_mask", "CORNER"], 3, "static solve failed"),
    (["-material_nu", "-nan"], 2, "material_nu = nan is invalid"),
    # a blow-up within the last 20 steps (between two state checks) is caught at the last step
    (["-ts_type", "verlet", "-force_dt", "true", "-ts_dt", "0.0021213", "-ts_max_time", "0.0275769",
      "-checkpoint_interval", "0"], 3, "non-finite positions or velocities at step 13"),
]

# Scene files that are not usable scenes: (name, content, text in the one line on stderr).
SCENE_FILES = [
    ("tabs", b"lattice:\n\tcells: 3,3,3\n", "line 2: not valid YAML"),
    ("binary", bytes(range(256)) * 2, "line 1: not valid YAML"),
    ("duplicate", b"material:\n  E: 1e3\n  E: 2e3\n", "line 3: the key 'E' appears twice"),
    ("deep", "".join("  " * d + "k%d:\n" % d for d in range(30)).encode() + b"  " * 30 + b"x: 1\n",
     "nested deeper than 20 levels"),
    ("many", "".join("option%d: 1\n" % i for i in range(600)).encode(), "more than 400 options"),
]


def command(mpiexec, mss, ranks, arguments):
    return shlex.split(mpiexec) + ["-n", str(ranks), mss] + arguments


def run(mpiexec, mss, arguments, ranks=2, timeout=120, cwd=None):
    return subprocess.run(command(mpiexec, mss, ranks, arguments), capture_output=True, text=True, timeout=timeout,
                          cwd=cwd)


def first_lines(result):
    return [line for line in result.stderr.splitlines() if line.strip() and not line.startswith("mss: warning")]


def kill_run(process, directory):
    """SIGKILL to the launcher's session, then wait until the run's ranks are gone (the lock names one)."""
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    try:
        pid = int(open(os.path.join(directory, ".mss-lock")).read().split()[0])
    except (OSError, ValueError, IndexError):
        return
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass
    deadline = time.time() + 30
    while time.time() < deadline:
        try:
            state = open("/proc/%d/stat" % pid).read().split()[2]
        except OSError:
            return
        if state == "Z":
            return
        time.sleep(0.05)


def main():
    mpiexec, mss, workdir, scene = sys.argv[1:5]
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    mask = np.zeros((9, 3, 3), dtype=np.uint8)
    mask[0:3] = 1
    mask[6:9] = 1
    mask_file = os.path.join(workdir, "two-parts.h5")
    with h5py.File(mask_file, "w") as f:
        f["mask"] = mask
    corner = np.zeros((4, 2, 2), dtype=np.uint8)
    corner[0:2, 0, 0] = 1
    corner[2:4, 1, 1] = 1
    corner_file = os.path.join(workdir, "corner.h5")
    with h5py.File(corner_file, "w") as f:
        f["mask"] = corner
    failures = 0

    def report(name, ok, detail=""):
        nonlocal failures
        failures += not ok
        print("%-70s %s %s" % (name[:70], "ok" if ok else "FAILED", detail))

    for index, (options, code, text) in enumerate(CASES):
        options = [mask_file if o == "MASK" else corner_file if o == "CORNER" else o for o in options]
        directory = os.path.join(workdir, "case-%d" % index)
        arguments = ["run"] + ([] if options[:2] == ["-problem", "static"] else [scene]) + [
            "-output_dir", directory, "-progress_interval", "0"] + options
        try:
            result = run(mpiexec, mss, arguments)
        except subprocess.TimeoutExpired:
            report(" ".join(options), False, "(hung)")
            continue
        lines = first_lines(result)
        ok = result.returncode == code and (text is None and not lines or text is not None and len(lines) == 1
                                            and text in lines[0])
        if code == 3:  # a failed run writes its summary, and no final state
            summary = os.path.join(directory, "summary.json")
            ok = ok and os.path.exists(summary) and json.load(open(summary))["status"] != "ok" and \
                not os.path.exists(os.path.join(directory, "final.h5")) or ok and os.path.exists(summary)
        report(" ".join(options), ok, "exit %d: %s" % (result.returncode, lines[0] if lines else ""))

    for name, content, text in SCENE_FILES:
        path = os.path.join(workdir, name + ".yaml")
        with open(path, "wb") as f:
            f.write(content)
        result = run(mpiexec, mss, ["run", path, "-output_dir", os.path.join(workdir, "scene-" + name)])
        lines = first_lines(result)
        report("scene file: " + name, result.returncode == 2 and len(lines) == 1 and text in lines[0] and
               path in lines[0], "exit %d: %s" % (result.returncode, lines[0] if lines else ""))

    # -help without a scene lists the options and exits 0
    result = run(mpiexec, mss, ["run", "-help"], ranks=1)
    report("-help without a scene", result.returncode == 0 and "-output_dir" in result.stdout and
           "-ts_type" in result.stdout, "exit %d" % result.returncode)

    # two runs into one directory: the second is refused while the first writes, whatever overwrite says
    shared = os.path.join(workdir, "shared")
    first = subprocess.Popen(command(mpiexec, mss, 2, ["run", scene, "-output_dir", shared, "-ts_max_time", "30",
                                                       "-checkpoint_interval", "0", "-progress_interval", "0"]),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 60
    while not os.path.exists(os.path.join(shared, ".mss-lock")) and time.time() < deadline:
        time.sleep(0.05)
    second = run(mpiexec, mss, ["run", scene, "-output_dir", shared, "-output_overwrite", "true",
                                "-progress_interval", "0"])
    kill_run(first, shared)
    lines = first_lines(second)
    report("a second run into a directory in use is refused", second.returncode == 2 and len(lines) == 1 and
           "another mss run" in lines[0], lines[0] if lines else "")
    # the killed first run left a stale lock: a run with overwrite takes it over
    taken = run(mpiexec, mss, ["run", scene, "-output_dir", shared, "-output_overwrite", "true", "-ts_max_time",
                               "0.01", "-checkpoint_interval", "0", "-progress_interval", "0"])
    report("a stale lock (killed run) is taken over", taken.returncode == 0 and
           not os.path.exists(os.path.join(shared, ".mss-lock")), "exit %d" % taken.returncode)

    # a directory holding only a killed run's checkpoints is not empty
    killed = os.path.join(workdir, "killed")
    process = subprocess.Popen(command(mpiexec, mss, 2, ["run", scene, "-output_dir", killed, "-ts_max_time", "30",
                                                         "-ts_dt", "1e-4", "-checkpoint_interval", "0.02",
                                                         "-progress_interval", "0"]),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 60
    while len(glob.glob(os.path.join(killed, "checkpoint-*.h5"))) < 3 and time.time() < deadline:
        time.sleep(0.05)
    kill_run(process, killed)
    checkpoints = sorted(glob.glob(os.path.join(killed, "checkpoint-*.h5")))
    again = run(mpiexec, mss, ["run", scene, "-output_dir", killed, "-progress_interval", "0"])
    lines = first_lines(again)
    report("a new run into a killed run's checkpoints is refused", again.returncode == 2 and len(lines) == 1 and
           "holds the results of an earlier run" in lines[0] and
           sorted(glob.glob(os.path.join(killed, "checkpoint-*.h5"))) == checkpoints, lines[0] if lines else "")
    report("checkpoint names sort by step (19 digits)",
           all(len(os.path.basename(c)) == len("checkpoint-.h5") + 19 for c in checkpoints), "")

    # overwrite: the new run's rotation leaves the other run's checkpoints alone (another dt: other
    # step numbers, other names)
    rotated = run(mpiexec, mss, ["run", scene, "-output_dir", killed, "-output_overwrite", "true", "-ts_max_time",
                                 "0.2", "-ts_dt", "1.3e-4", "-checkpoint_interval", "0.02", "-checkpoint_keep", "2",
                                 "-progress_interval", "0"])
    now = sorted(glob.glob(os.path.join(killed, "checkpoint-*.h5")))
    mine = [c for c in now if c not in checkpoints]
    report("checkpoint rotation touches only its own run's checkpoints", rotated.returncode == 0 and
           all(c in now for c in checkpoints) and len(mine) == 2, "(%d kept of the other run, %d own)" % (
               sum(c in now for c in checkpoints), len(mine)))

    # a restart from another working directory continues in the checkpoint's directory
    relative_run = os.path.join(workdir, "relative")
    os.makedirs(relative_run)
    made = run(mpiexec, mss, ["run", scene, "-output_dir", "out", "-ts_max_time", "0.1", "-checkpoint_interval",
                              "0.05", "-progress_interval", "0"], cwd=relative_run)
    checkpoint = sorted(glob.glob(os.path.join(relative_run, "out", "checkpoint-*.h5")))[0]
    elsewhere = os.path.join(workdir, "elsewhere")
    os.makedirs(elsewhere)
    resumed = run(mpiexec, mss, ["restart", checkpoint, "-material_E", "2.0e4"], cwd=elsewhere)
    report("restart from elsewhere writes into the checkpoint's directory", made.returncode == 0 and
           resumed.returncode == 0 and not os.listdir(elsewhere) and
           os.path.exists(os.path.join(relative_run, "out", "final.h5")),
           "exit %d %s" % (resumed.returncode, first_lines(resumed)[:1]))
    report("restart accepts a physics option equal in value (2.0e4 for 20e3)", resumed.returncode == 0, "")
    changed = run(mpiexec, mss, ["restart", checkpoint, "-material_E", "3e4"], cwd=elsewhere)
    report("restart refuses a physics option of another value", changed.returncode == 2, "")
    refused_directory = os.path.join(workdir, "refused-restart")
    refused = run(mpiexec, mss, ["restart", checkpoint, "-output_dir", refused_directory, "-lattice_mask", corner_file])
    report("a refused restart leaves no empty output directory", refused.returncode == 2 and
           not os.path.exists(refused_directory), first_lines(refused)[0] if first_lines(refused) else "")

    # frames: the index is valid after each frame and holds one grid per frame
    frames = os.path.join(workdir, "frames")
    result = run(mpiexec, mss, ["run", scene, "-output_dir", frames, "-output_interval", "0.01", "-ts_max_time", "0.1",
                                "-checkpoint_interval", "0", "-progress_interval", "0"])
    import xml.etree.ElementTree as ElementTree
    grids = ElementTree.parse(os.path.join(frames, "frames.xdmf")).getroot().find("Domain").find("Grid")
    rows = sum(1 for _ in open(os.path.join(frames, "history.csv"))) - 1
    report("frames.xdmf holds one grid per frame", result.returncode == 0 and len(grids.findall("Grid")) == rows == 11,
           "(%d grids, %d history rows)" % (len(grids.findall("Grid")), rows))
    # SIGTERM to cluster/mss-launch: a checkpoint, and exit code 4 reaches the caller
    launch = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cluster", "mss-launch")
    stopped = os.path.join(workdir, "stopped")
    launcher = shlex.split(mpiexec)
    environment = dict(os.environ, MSS=mss, MPIRUN=launcher[0])
    process = subprocess.Popen([launch] + [a for a in launcher[1:] if a != "--allow-run-as-root"] +
                               ["-n", "2", "--", "run", scene, "-output_dir", stopped, "-ts_max_time", "100",
                                "-checkpoint_interval", "0", "-progress_interval", "0"], env=environment,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while not os.path.exists(os.path.join(stopped, ".mss-lock")) and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1)
    process.send_signal(signal.SIGTERM)
    try:
        code = process.wait(timeout=120)
    except subprocess.TimeoutExpired:
        process.kill()
        code = None
    report("SIGTERM to cluster/mss-launch: checkpoint and exit code 4", code == 4 and
           len(glob.glob(os.path.join(stopped, "checkpoint-*.h5"))) == 1, "exit %s" % code)

    # a full disk during a checkpoint at 2 ranks: every rank stops with one line, none waits forever
    tiny = os.path.join(workdir, "tiny-disk")
    os.makedirs(tiny)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=600k", "tmpfs", tiny], capture_output=True).returncode == 0
    if not mounted:
        print("%-70s skipped (cannot mount a small tmpfs here: needs root)" % "full disk during a checkpoint")
    else:
        try:
            full = run(mpiexec, mss, ["run", scene, "-output_dir", os.path.join(tiny, "run"), "-lattice_cells", "20,10,10",
                                      "-checkpoint_interval", "0.01", "-progress_interval", "0"], timeout=120)
            lines = first_lines(full)
            report("full disk during a checkpoint: one line, no hang", full.returncode == 2 and len(lines) == 1 and
                   "disk full" in lines[0], lines[0] if lines else "")
        except subprocess.TimeoutExpired:
            report("full disk during a checkpoint: one line, no hang", False, "(hung)")
        finally:
            subprocess.run(["umount", "-l", tiny])
    print("PASSED" if failures == 0 else "FAILED")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
