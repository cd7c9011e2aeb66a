#!/usr/bin/python3
"""Rigid tools and contact (runs/tools/), for CTest:

    tool_contact_check.py MPIEXEC MSS WORKDIR

1. Hertz indentation (reduced): a frictionless sphere pressed 0.8 mm into a block of 1 mm cells
   (contact radius about 2 h): at depths 0.4-0.8 mm the force is within 25 % of Hertz's
   4/3 E/(1 - nu^2) R^1/2 d^3/2 (the coarse contact and the finite block stiffen it), the fitted
   exponent of F(d) is 1.5 +- 0.25, and every load step converges within 20 Newton iterations
   (3 where the set of particles in contact does not change; more where it does). Quasi-static
   dynamics (Verlet, the sphere pressed over 0.3 s, mass-damped, 0.2 s to settle) ends with the
   static force within 1e-3, and so does implicit_volume (the contact implicit) at its default step,
   at least twice the explicit contact's stable step.
2. Friction: the pressed block moved sideways slides with a tangential force within 3 % of mu N,
   Newton converging in at most 8 iterations per load step (the direct solver takes the sliding
   force's whole derivative: quadratic), and, moved less, sticks (tangential force below mu N, its bottom face moving under 3 % of the
   top).
3. The live loop: runs/tools/tool_client.py drives the probe along a circle against mss at 1 and
   2 ranks; every sample is answered with one step (the implicit contact does not bound
   implicit_volume's step), the probe touches the tissue, and the two runs' forces
   agree within 1e-9 relative (the lockstep protocol makes the run reproducible).
4. Checkpoints: a frictional capsule dragged along a path, restarted from its mid-run checkpoint,
   ends bitwise where the continuous run ends (same rank count), and within 1e-10 at 1 and 4 vs 2
   ranks. The same slide with alpha2 (the contact in the Newton matrix) ends "ok" in contact, and
   with realtime true it takes at least its simulated time and records the lag.
5. Frames: each frame holds the contact traction and pressure per particle and the tool's own
   grid (frames.xdmf: a spatial collection per time), the tool's points centred where history.csv
   puts the tool; where pvpython is installed, ParaView reads the body and the tool as two blocks
   with the contact fields.
6. Grasp and pull (runs/tools/grasp.yaml): at mu = 0.5 the capsules lift the ellipsoid off the
   floor and hold it; at mu = 0.05 it slips out and lies on the floor at the end.
7. Bad tool options get one line naming the option and a non-zero exit.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from run_checks import run  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
TOOLS = os.path.join(ROOT, "runs", "tools")


def summary(directory):
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def newton_iterations(stdout):
    """The Newton iterations of each load step, from mss's lines 'load L converged in N Newton iterations'."""
    return [int(line.split()[-4]) for line in stdout.splitlines() if "Newton iterations" in line]


def fail(message):
    sys.exit("FAILED: " + message)


def check_hertz(mpiexec, mss, work):
    directory = os.path.join(work, "hertz")
    result = run(mpiexec, mss, 2, os.path.join(TOOLS, "hertz_indentation.yaml"), directory, [])
    iterations = newton_iterations(result.stdout)
    rows = list(csv.DictReader(open(os.path.join(directory, "history.csv"))))[1:]
    E, nu, R, top = 1e4, 0.3, 0.006, 0.014
    depths = np.array([top - float(r["tool_probe_z"]) for r in rows])
    forces = np.array([4 * float(r["tool_probe_force_z"]) for r in rows])
    hertz = 4 / 3 * E / (1 - nu * nu) * math.sqrt(R) * depths ** 1.5
    deep = depths >= 0.4e-3 - 1e-12
    exponent = np.polyfit(np.log(depths[deep]), np.log(forces[deep]), 1)[0]
    for d, f, h in zip(depths, forces, hertz):
        print("hertz: d = %.2e m, F = %.4e N, Hertz %.4e N, ratio %.3f" % (d, f, h, f / h))
    print("hertz: exponent %.3f, Newton iterations per load step %s" % (exponent, iterations))
    if not np.all(np.abs(forces[deep] / hertz[deep] - 1) < 0.25):
        fail("indentation force off Hertz by more than 25 %")
    if abs(exponent - 1.5) > 0.25:
        fail("force-depth exponent %.3f is not 1.5 +- 0.25" % exponent)
    if len(iterations) != 4 or max(iterations) > 20:
        fail("Newton needed %s iterations per load step (more than 20)" % iterations)
    dynamic = os.path.join(work, "hertz-dynamic")
    run(mpiexec, mss, 2, os.path.join(TOOLS, "hertz_indentation.yaml"), dynamic,
        ["-problem", "dynamic", "-ts_max_time", "0.5", "-tool_probe_ramp", "0.3", "-damping_mass", "30",
         "-output_interval", "0"])
    quasi_static = 4 * summary(dynamic)["tools"]["probe"]["force"][2]
    print("hertz: quasi-static dynamic force %.6e N, static %.6e N" % (quasi_static, forces[-1]))
    if abs(quasi_static / forces[-1] - 1) > 1e-3:
        fail("the quasi-static indentation does not end at the static force")
    # implicit_volume, the contact implicit: its default step beyond the explicit contact's limit
    # 2 / sqrt(k / m) (default k = 10 E h / (1 - nu^2), m of a corner particle rho h^3 / 8)
    implicit = os.path.join(work, "hertz-implicit-volume")
    run(mpiexec, mss, 2, os.path.join(TOOLS, "hertz_indentation.yaml"), implicit,
        ["-problem", "dynamic", "-ts_type", "implicit_volume", "-ts_max_time", "0.5", "-tool_probe_ramp", "0.3",
         "-damping_mass", "30", "-output_interval", "0"])
    s = summary(implicit)
    h, k = 1e-3, 10 * E * 1e-3 / (1 - nu * nu)
    contact_limit = 2 / math.sqrt(k / (1000 * h ** 3 / 8))
    implicit_force = 4 * s["tools"]["probe"]["force"][2]
    print("hertz: implicit_volume, dt %.3g s (%.2f times the explicit contact limit %.3g s): force %.6e N" %
          (s["dt"], s["dt"] / contact_limit, contact_limit, implicit_force))
    if s["dt"] < 2 * contact_limit:
        fail("implicit_volume's step is still bounded by the contact stiffness")
    if abs(implicit_force / forces[-1] - 1) > 1e-3:
        fail("the quasi-static indentation with implicit_volume does not end at the static force")


def check_friction(mpiexec, mss, work):
    mu = 0.5
    for dx, slides in [(0.003, True), (0.0005, False)]:
        directory = os.path.join(work, "friction-%g" % dx)
        result = run(mpiexec, mss, 2, os.path.join(TOOLS, "friction_block.yaml"), directory,
                     ["-bc_z1_displacement", "%g,0,-0.001" % dx])
        iterations = newton_iterations(result.stdout)
        s = summary(directory)
        force = s["tools"]["floor"]["force"]
        ratio = math.hypot(force[0], force[1]) / abs(force[2])
        bottom = s["faces"]["z0"]["mean_displacement"][0]
        print("friction: top moved %g m: tangential / normal force %.4f (mu %g), bottom moved %.3g m, "
              "Newton iterations per load step %s" % (dx, ratio, mu, bottom, iterations))
        if slides and max(iterations) > 8:
            fail("sliding block: Newton needed %s iterations per load step (more than 8: not quadratic)" %
                 iterations)
        if slides and abs(ratio / mu - 1) > 0.03:
            fail("sliding block: tangential force %.4f N is not mu N within 3 %%" % ratio)
        if not slides and (ratio > 0.97 * mu or abs(bottom) > 0.03 * dx):
            fail("sticking block slid (ratio %.4f, bottom moved %.3g m)" % (ratio, bottom))


def live_run(mpiexec, mss, work, ranks):
    directory = os.path.join(work, "live-%d" % ranks)
    socket_path = os.path.join("/tmp", "mss-check-%d-%d.sock" % (os.getpid(), ranks))
    forces = os.path.join(work, "forces-%d.csv" % ranks)
    client = subprocess.Popen([sys.executable, os.path.join(TOOLS, "tool_client.py"), "--socket", socket_path,
                               "--start", "0.05,0.05,0.1201", "--period", "0.2", "--output", forces],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        run(mpiexec, mss, ranks, os.path.join(TOOLS, "live_probe.yaml"), directory,
            ["-tool_probe_input", socket_path, "-ts_max_time", "0.15"])
        out, err = client.communicate(timeout=60)
    finally:
        if client.poll() is None:
            client.kill()
    if client.returncode != 0:
        fail("tool_client.py: %s %s" % (out, err))
    s = summary(directory)["tools"]["probe"]
    samples = np.loadtxt(forces, delimiter=",", skiprows=1)
    print("live loop at %d ranks: %d samples, largest force %.4g N, wall per sample median %.3g s, p99 %.3g s" %
          (ranks, len(samples), np.abs(samples[:, 3]).max(), s["sample_wall_seconds"]["median"],
           s["sample_wall_seconds"]["p99"]))
    if len(samples) != 150 or s["samples"] != 150:
        fail("the live loop answered %d samples of 150" % len(samples))
    if samples[:, 7].max() < 3 or np.abs(samples[:, 3]).max() <= 0:
        fail("the probe never pressed on the tissue")
    if summary(directory)["dt"] < 1e-3 * (1 - 1e-9):
        fail("the live loop takes more than one step per 1 ms sample (dt %g s)" % summary(directory)["dt"])
    return samples


def check_live_loop(mpiexec, mss, work):
    one, two = live_run(mpiexec, mss, work, 1), live_run(mpiexec, mss, work, 2)
    scale = np.abs(one[:, 1:4]).max()
    difference = np.abs(one[:, 1:4] - two[:, 1:4]).max() / scale
    print("live loop: 1 vs 2 ranks, largest force difference %.3g relative" % difference)
    if difference > 1e-9 or np.any(one[:, 4:8] != two[:, 4:8]):
        fail("the live loop differs between 1 and 2 ranks")


def final_state(directory):
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        return f["position"][...], f["velocity"][...]


def check_restart(mpiexec, mss, work):
    scene = os.path.join(TOOLS, "sliding_probe.yaml")
    continuous = os.path.join(work, "slide")
    run(mpiexec, mss, 2, scene, continuous, ["-checkpoint_interval", "0.1", "-checkpoint_keep", "5"])
    checkpoints = sorted(n for n in os.listdir(continuous) if n.startswith("checkpoint-"))
    middle = os.path.join(continuous, checkpoints[0])
    with h5py.File(middle, "r") as f:
        if "tool_probe_anchor" not in f or "tool_scalars" not in f:
            fail("the checkpoint holds no tool state")
    restarted = os.path.join(work, "slide-restart")
    command = mpiexec.split() + ["-n", "2", mss, "restart", middle, "-output_dir", restarted, "-progress_interval", "0"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if result.returncode != 0:
        fail("restart: %s %s" % (result.stdout, result.stderr))
    a, b = final_state(continuous), final_state(restarted)
    contacts = summary(continuous)["tools"]["probe"]["contacts"]
    print("restart: %d contacts at the end, restarted == continuous: %s" %
          (contacts, all(np.array_equal(x, y) for x, y in zip(a, b))))
    if not all(np.array_equal(x, y) for x, y in zip(a, b)):
        fail("the restarted run does not end bitwise where the continuous one does")
    if summary(continuous)["tools"]["probe"] != summary(restarted)["tools"]["probe"]:
        fail("the restarted run's tool summary differs")
    for ranks in (1, 4):
        other = os.path.join(work, "slide-%d" % ranks)
        run(mpiexec, mss, ranks, scene, other, [])
        c = final_state(other)
        difference = np.abs(c[0] - a[0]).max() / np.abs(a[0]).max()
        print("ranks: %d vs 2 ranks, positions differ by %.3g relative" % (ranks, difference))
        if difference > 1e-10:
            fail("the frictional slide depends on the rank count")
    implicit = os.path.join(work, "slide-alpha2")
    run(mpiexec, mss, 2, scene, implicit, ["-ts_type", "alpha2", "-ts_dt", "0.01", "-ts_max_time", "0.1"])
    s = summary(implicit)
    print("alpha2: %s, %d contacts, %d Newton iterations in %d steps" %
          (s["status"], s["tools"]["probe"]["contacts"], s["solver"]["nonlinear_iterations"], s["steps"]))
    if s["status"] != "ok" or s["tools"]["probe"]["contacts"] == 0:
        fail("alpha2 with a frictional tool did not end in contact")
    paced = os.path.join(work, "slide-realtime")
    run(mpiexec, mss, 2, scene, paced, ["-realtime", "true", "-ts_max_time", "0.1"])
    s = summary(paced)
    print("realtime: 0.1 s simulated in %.3f s of loop, largest lag %.3g s over %d steps" %
          (s["loop_seconds"], s["realtime"]["lag_maximum"], s["realtime"]["steps"]))
    if s["loop_seconds"] < 0.1 * (1 - 0.02) or s["realtime"]["steps"] != s["steps"]:
        fail("realtime true did not pace the run to the wall clock")


def check_frames(mpiexec, mss, work):
    directory = os.path.join(work, "frames")
    run(mpiexec, mss, 2, os.path.join(TOOLS, "sliding_probe.yaml"), directory, ["-output_interval", "0.05"])
    index = open(os.path.join(directory, "frames.xdmf")).read()
    rows = list(csv.DictReader(open(os.path.join(directory, "history.csv"))))
    if index.count('<Grid Name="tool_probe"') != len(rows) or 'CollectionType="Spatial"' not in index:
        fail("frames.xdmf has no tool grid in every frame")
    largest = 0
    for frame, row in enumerate(rows):
        with h5py.File(os.path.join(directory, "frames", "frame-%06d.h5" % frame), "r") as f:
            pressure, points = f["contact_pressure"][...], f["tool_probe_points"][...]
            largest = max(largest, pressure.max())
        centre = np.array([float(row["tool_probe_" + a]) for a in "xyz"])
        # the capsule's mesh is symmetric about its centre
        if np.abs(points.mean(axis=0) - centre).max() > 1e-9:
            fail("frame %d: the tool's grid is not where history.csv puts the tool" % frame)
    print("frames: %d frames with the tool's grid, largest contact pressure %.4g Pa" % (len(rows), largest))
    if not largest > 0:
        fail("no contact pressure in the frames")
    if shutil.which("pvpython"):
        check_frames_in_paraview(os.path.join(directory, "frames.xdmf"), len(rows), largest)


PARAVIEW_SCRIPT = """
import sys
from paraview.simple import XDMFReader, servermanager
reader = XDMFReader(FileNames=[sys.argv[1]])
reader.UpdatePipeline(reader.TimestepValues[-1])
data = servermanager.Fetch(reader)
names = [data.GetMetaData(i).Get(data.NAME()) for i in range(data.GetNumberOfBlocks())]
body = data.GetBlock(0)
pressure = body.GetPointData().GetArray("contact_pressure")
traction = body.GetPointData().GetArray("contact_traction")
print(len(reader.TimestepValues), data.GetNumberOfBlocks(), names[1], data.GetBlock(1).GetNumberOfCells(),
      pressure.GetRange()[1] if pressure else -1, traction.GetNumberOfComponents() if traction else -1)
"""


def check_frames_in_paraview(index, frames, largest):
    script = os.path.join(os.path.dirname(index), "read_frames.py")
    with open(script, "w") as f:
        f.write(PARAVIEW_SCRIPT)
    result = subprocess.run(["pvpython", script, index], capture_output=True, text=True, timeout=300)
    lines = [line for line in result.stdout.splitlines() if line.strip()]
    if result.returncode != 0 or not lines:
        fail("pvpython could not read %s: %s" % (index, result.stderr[-2000:]))
    times, blocks, name, triangles, pressure, components = lines[-1].split()
    print("paraview: %s times, %s blocks (body, %s with %s triangles), largest contact pressure %s Pa" %
          (times, blocks, name, triangles, pressure))
    if int(times) != frames or int(blocks) != 2 or not name.startswith("tool_probe") or int(triangles) <= 0 \
            or float(pressure) <= 0 or int(components) != 3:
        fail("ParaView does not show the body with its contact fields and the tool's grid")


def check_grasp(mpiexec, mss, work):
    for mu, held in [(0.5, True), (0.05, False)]:
        directory = os.path.join(work, "grasp-%g" % mu)
        run(mpiexec, mss, 2, os.path.join(TOOLS, "grasp.yaml"), directory,
            ["-tool_left_friction", str(mu), "-tool_right_friction", str(mu), "-output_interval", "0"])
        tools = summary(directory)["tools"]
        lowest = final_state(directory)[0][:, 2].min()
        carried = -(tools["left"]["force"][2] + tools["right"]["force"][2])
        print("grasp at mu %g: lowest point %.4f m, the capsules carry %.3f N, the floor %.3f N (%d contacts)" %
              (mu, lowest, carried, -tools["floor"]["force"][2], tools["floor"]["contacts"]))
        if held and (lowest < 0.01 or tools["floor"]["contacts"] != 0):
            fail("the grasp at mu = 0.5 did not hold the body off the floor")
        if not held and (lowest > 0.002 or tools["floor"]["contacts"] == 0):
            fail("the body did not slip out of the grasp at mu = 0.05")


BAD = [
    (["-tool_probe_shape", "cone"], "tool_probe_shape"),
    (["-tool_probe_radius", "0"], "tool_probe_radius"),
    (["-tool_probe_path", "0,0.02,0.04,0.0501;0,0.03,0.04,0.05"], "times must increase"),
    (["-tool_probe_path", "0,0.02,0.04,0.02"], "starts inside the body"),
    (["-tool_probe_velocity", "0,0,-1"], "more than one motion"),
    (["-tool_probe_friction", "-1"], "tool_probe_friction"),
]


def check_bad_input(mpiexec, mss, work):
    scene = os.path.join(TOOLS, "sliding_probe.yaml")
    for options, expected in BAD:
        directory = os.path.join(work, "bad")
        result = run(mpiexec, mss, 1, scene, directory, options + ["-ts_max_time", "0.001"], check=False)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        print("bad input %s: exit %d: %s" % (" ".join(options), result.returncode, lines[:1]))
        if result.returncode == 0 or not any(expected in line for line in lines):
            fail("bad input %s was not refused naming '%s'" % (options, expected))


def main():
    mpiexec, mss, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    check_hertz(mpiexec, mss, work)
    check_friction(mpiexec, mss, work)
    check_live_loop(mpiexec, mss, work)
    check_restart(mpiexec, mss, work)
    check_frames(mpiexec, mss, work)
    check_grasp(mpiexec, mss, work)
    check_bad_input(mpiexec, mss, work)
    shutil.rmtree(work, ignore_errors=True)
    print("tool contact checks passed")


if __name__ == "__main__":
    main()
