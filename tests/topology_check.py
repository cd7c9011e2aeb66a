#!/usr/bin/python3
"""Topology changes during a run (runs/topology/), for CTest:

    topology_check.py MPIEXEC MSS WORKDIR

1. Cut bar (runs/topology/cut_bar.yaml): a blade sweeps through the whole cross-section of a bar
   under tension: all 16 faces of the section separate (350 particles from 325: the 25 lattice
   points of the section split), the reaction on x1 falls below 3 % of its value before the cut,
   and the halves part by more than half the pull. The same at 1, 2 and 4 ranks within 1e-10 of
   the largest displacement; two runs at 3 ranks are bitwise equal. Where pvpython is installed, ParaView reads the frames: the body in
   its mesh of each time, the separated faces as their own grid.
   Under a pushing tool with friction (tests/scenes/cut_bar_probe.yaml) the cuts are applied in
   place as well, bitwise the run set up anew at each cut, at 1 and 2 ranks.
2. Restart: the cut bar with checkpoints at 2 ranks, restarted from a checkpoint written while
   the blade was cutting: the final state equals the continuous run's bit for bit at 2 ranks and
   within 1e-10 at 1 and 4 ranks; the frames keep one mesh per topology, and the restart's
   frames.xdmf is the continuous run's.
3. Resection (runs/topology/resection.yaml): the base reaction before the removal is the block's
   weight and after it the weight of the cells left (each within 0.5 %); the summary counts the
   removed cells; 1 and 2 ranks agree within 1e-10; a restart from the checkpoint of the removal's
   step (written before the removal) removes the same cells and ends bitwise where the continuous
   run ends. The removal is applied in place (implicit_volume and verlet) and agrees within 1e-10
   with the same run setting the system up anew; restarts from checkpoints before and after an
   in-place removal end bitwise. Cells removed across the cut bar's cut (the particles at its
   points change) in place under Verlet, implicit_volume and alpha2: within 1e-10 of the runs set
   up anew. The static version (runs/topology/resection_static.yaml, removal after the load step
   at half the load, in place): base reactions of half and all the weight of the cells left.
4. Rebalancing: a resection that leaves one of 2 ranks with half its cells partitions the cells
   anew; a cut keeps the partition; a restart after the rebalance is bitwise.
   A resection in a label map counts each label's cells left (a label without cells: V/V0 null).
5. Tearing (runs/topology/tear_strip.yaml, and quasi-statically tear_strip_static.yaml): the first
   face to tear is the one at the notch's root, the tear runs through the whole ligament (9
   faces), every tear applied in place, and 1 and 2 ranks agree within 1e-10.
6. The live loop (runs/tools/live_probe.yaml with runs/tools/tool_client.py) goes on across a
   resection: every sample is answered. A live blade (runs/topology/live_incision.yaml) driven
   along a circle by the client cuts the same circular incision at 1 and 2 ranks.
7. Integrators across changes: the cut bar with alpha2 (direct solver, and CG + GAMG at 2 ranks)
   ends ok, cut through, in place; alpha2, bdf, rk, basicsymplectic and Verlet with stiffness
   damping apply the cuts in place, equal to the runs set up anew at each cut (bitwise for rk and
   basicsymplectic, within 1e-12 with stiffness damping, 1e-9 for the implicit ones). The cut bar
   at a tenth of its cell size (203,401 particles at 1 rank, Verlet's streaming pass with one 1/m
   per particle) cut through in place: bitwise the run set up anew at each cut.
8. Bad topology options get one line naming the option and exit code 2 (the cell multigrid is
   refused with topology changes: its coarse lattice has one particle per lattice point).
"""
import csv
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from run_checks import run  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
SCENES = os.path.join(ROOT, "runs", "topology")


def fail(message):
    sys.exit("FAILED: " + message)


def summary(directory):
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def history(directory):
    with open(os.path.join(directory, "history.csv")) as f:
        return list(csv.DictReader(f))


def final_state(directory):
    with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
        return f["particle_id"][...], f["position"][...], f["velocity"][...]


def compare(a, b, scale, what, tolerance=1e-10):
    ids_a, x_a, v_a = final_state(a)
    ids_b, x_b, v_b = final_state(b)
    if not np.array_equal(ids_a, ids_b):
        fail("%s: the particles differ" % what)
    difference = np.abs(x_a - x_b).max() / scale
    print("%s: largest position difference %.3g of the displacement scale" % (what, difference))
    if difference > tolerance:
        fail("%s: positions differ by %.3g" % (what, difference))
    return difference, np.array_equal(x_a, x_b) and np.array_equal(v_a, v_b)


def run_at(mpiexec, mss, work, name, ranks, options):
    """The scene runs/topology/NAME.yaml at each rank count; their directories."""
    directories = []
    for count in ranks:
        directory = os.path.join(work, "%s-%d" % (name, count))
        run(mpiexec, mss, count, os.path.join(SCENES, name + ".yaml"), directory, options)
        directories.append(directory)
    return directories


def restart_copy(mpiexec, mss, ranks, continuous, checkpoint, directory):
    """Restarts a copy of a run's directory from one of its checkpoints (its final state removed)."""
    shutil.rmtree(directory, ignore_errors=True)
    shutil.copytree(continuous, directory)
    os.remove(os.path.join(directory, "final.h5"))
    command = mpiexec.split() + ["-n", str(ranks), mss, "restart", os.path.join(directory, checkpoint),
                                 "-progress_interval", "0"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if result.returncode != 0:
        fail("%s at %d ranks: exit %d\n%s%s" % (" ".join(command), ranks, result.returncode, result.stdout,
                                                result.stderr))


def check_cut_bar(mpiexec, mss, work):
    directories = run_at(mpiexec, mss, work, "cut_bar", (1, 2, 4), ["-ts_max_time", "0.8", "-output_interval", "0.01"])
    s = summary(directories[0])
    topology = s["topology"]
    print("cut bar: %d particles, %d cut faces, %d events, rebuilds %.3f s" %
          (s["particles"], topology["cut_faces"], topology["events"], topology["rebuild_seconds"]))
    if s["particles"] != 350 or topology["cut_faces"] != 16 or topology["separated_faces"] != 16:
        fail("the cut bar should end with 350 particles and 16 separated faces")
    rows = history(directories[0])
    before = max(abs(float(r["x1_reaction_x"])) for r in rows if 0.08 <= float(r["time"]) <= 0.1)
    after = max(abs(float(r["x1_reaction_x"])) for r in rows if float(r["time"]) >= 0.7)
    print("cut bar: x1 reaction %.4g N before the cut, at most %.3g N at the end" % (before, after))
    if not after < 0.03 * before:
        fail("the reaction did not fall to zero after the cut (%.3g of %.3g N)" % (after, before))
    ids, x, _ = final_state(directories[0])
    h = 0.005
    left = x[x[:, 0] < 0.5 * 0.063, 0].max()
    right = x[x[:, 0] > 0.5 * 0.063, 0].min()
    print("cut bar: the halves part by %.3g mm" % ((right - left) * 1e3))
    if not right - left > 0.5 * 0.003:
        fail("the two halves did not separate")
    for directory, ranks in zip(directories[1:], (2, 4)):
        compare(directories[0], directory, 0.003, "cut bar 1 vs %d ranks" % ranks)
    # repeated at 3 ranks: bitwise run to run, and the same as at 1 rank
    repeated = [run_at(mpiexec, mss, os.path.join(work, "repeat-%d" % n), "cut_bar", (3,),
                       ["-ts_max_time", "0.8", "-output_interval", "0.01"])[0] for n in (1, 2)]
    _, bitwise = compare(repeated[0], repeated[1], 0.003, "cut bar at 3 ranks, run twice")
    if not bitwise:
        fail("two runs of the cut bar at 3 ranks differ")
    compare(directories[0], repeated[0], 0.003, "cut bar 1 vs 3 ranks")
    # every cut applied in place (Verlet, a blade only), at every rank count; set up anew on
    # request, the same state to round-off
    for directory in directories + repeated:
        t = summary(directory)["topology"]
        if t["in_place"] != t["events"] or t["rebuild_seconds"] != 0:
            fail("%s: %d of %d changes applied in place" % (directory, t["in_place"], t["events"]))
    rebuilt = run_at(mpiexec, mss, os.path.join(work, "rebuilt"), "cut_bar", (2,),
                     ["-ts_max_time", "0.8", "-output_interval", "0.01", "-topology_in_place", "false"])[0]
    if summary(rebuilt)["topology"]["in_place"] != 0:
        fail("topology_in_place false still applied a change in place")
    _, bitwise = compare(directories[1], rebuilt, 0.003, "cut bar in place vs set up anew (2 ranks)")
    if not bitwise:
        fail("the cut bar in place differs from the run set up anew at each cut")
    # implicit_volume carries its state through as well: bitwise the run set up anew at each cut
    pressure = [run_at(mpiexec, mss, os.path.join(work, "implicit-volume-%s" % in_place), "cut_bar", (2,),
                       ["-ts_type", "implicit_volume", "-topology_in_place", in_place])[0]
                for in_place in ("true", "false")]
    if summary(pressure[0])["topology"]["in_place"] != summary(pressure[0])["topology"]["events"]:
        fail("implicit_volume did not apply the cuts in place")
    _, bitwise = compare(pressure[1], pressure[0], 0.003, "cut bar with implicit_volume, in place vs set up anew")
    if not bitwise:
        fail("implicit_volume in place differs from the run set up anew at each cut")
    check_paraview(directories[0])


def check_cut_under_probe(mpiexec, mss, work):
    """A cut under a pushing tool (tests/scenes/cut_bar_probe.yaml: a probe with friction pressing
    on the bar beside the cut plane): every cut applied in place (the contact surface found anew,
    the friction histories kept per particle) and bitwise the run set up anew at each cut, at 1
    and 2 ranks; the probe in contact at the end."""
    scene = os.path.join(ROOT, "tests", "scenes", "cut_bar_probe.yaml")
    for ranks in (1, 2):
        runs = []
        for in_place in ("true", "false"):
            directory = os.path.join(work, "cut-under-probe-%s-%d" % (in_place, ranks))
            run(mpiexec, mss, ranks, scene, directory, ["-topology_in_place", in_place])
            runs.append(directory)
        s = summary(runs[0])
        t, probe = s["topology"], s["tools"]["probe"]
        print("cut under a probe, %d rank(s): %d of %d changes in place, %d faces; the probe in contact with %d "
              "particles, %.4g N down" % (ranks, t["in_place"], t["events"], t["cut_faces"], probe["contacts"],
                                          probe["force"][2]))
        if t["in_place"] != t["events"] or t["cut_faces"] != 16 or probe["contacts"] == 0:
            fail("the cut under the probe was not applied in place, or the probe lost contact")
        _, bitwise = compare(runs[0], runs[1], 0.003, "cut under a probe in place vs set up anew (%d ranks)" % ranks)
        if not bitwise:
            fail("the cut under the probe in place differs from the run set up anew at each cut")


def check_paraview(directory):
    """Where pvpython is installed: ParaView reads the first frame's body (192 cells, 325 points)
    and the last frame's body (350 points) with the 16 separated faces as 32 quadrilaterals."""
    if not shutil.which("pvpython"):
        print("pvpython not installed: the frames are not read back with ParaView")
        return
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "paraview_topology.py")
    result = subprocess.run(["pvpython", script, directory], capture_output=True, text=True, timeout=300)
    rows = [line.split() for line in result.stdout.splitlines() if len(line.split()) == 4]
    first = [(int(r[2]), int(r[3])) for r in rows if float(r[0]) == float(rows[0][0])]
    last = [(int(r[2]), int(r[3])) for r in rows if float(r[0]) != float(rows[0][0])]
    print("ParaView: first frame blocks %s, last frame blocks %s" % (first, last))
    if result.returncode != 0 or not first or first[0] != (192, 325) or len(last) < 2 or last[0] != (192, 350) \
            or last[1] != (32, 350):
        fail("ParaView does not read the cut bar's frames as expected\n%s%s" % (result.stdout, result.stderr))


def check_fragment(mpiexec, mss, work):
    """A fragment moves freely: the cut bar with gravity and x1 free, cut through at 0.1-0.15 s; the
    cut-off half falls at the terminal velocity g / damping_mass of mass-proportional damping (the
    half still attached hangs from x0 at rest)."""
    directory = os.path.join(work, "fragment")
    run(mpiexec, mss, 2, os.path.join(SCENES, "cut_bar.yaml"), directory,
        ["-bc_x1", "free", "-gravity", "0,0,-9.81", "-ts_max_time", "0.5"])
    ids, x, v = final_state(directory)
    points = 13 * 5 * 5
    grid_x = np.where(ids < points, ids % 13, ((ids - points) // 8) % 12 + ((ids - points) % 8) % 2)
    falling = v[grid_x >= 7, 2].mean()
    terminal = -9.81 / 20
    print("fragment: the cut-off half falls at %.4g m/s (terminal %.4g m/s); the attached half at %.3g m/s" %
          (falling, terminal, v[grid_x <= 5, 2].mean()))
    if abs(falling / terminal - 1) > 0.02 or abs(v[grid_x <= 5, 2].mean()) > 0.05 * abs(terminal):
        fail("the cut-off half does not fall freely")


def check_implicit(mpiexec, mss, work):
    """Implicit integrators rebuild their matrices and preconditioners after each change: the cut bar
    with alpha2 (direct solver at 1 rank, CG + GAMG at 2) ends ok, cut through, every cut applied
    in place. Every other formulation carries its state through a change in place as well (the
    state a checkpoint holds of it): alpha2, bdf, rk, basicsymplectic with damping, and Verlet
    with stiffness damping, each in place against the same run set up anew at each cut
    (topology_in_place false): bitwise for the explicit ones without matrices, within 1e-12 with
    stiffness damping (its K0's rows ordered differently) and within 1e-9 for the implicit ones
    (their Newton iterations stop at a tolerance, on matrices whose rows are ordered
    differently)."""
    scene = os.path.join(SCENES, "cut_bar.yaml")
    for ranks, solver in ((1, "direct"), (2, "gamg")):
        directory = os.path.join(work, "implicit-%s" % solver)
        run(mpiexec, mss, ranks, scene, directory, ["-ts_type", "alpha2", "-ts_dt", "0.002", "-linear_solver", solver])
        s = summary(directory)
        print("alpha2 with %s at %d ranks: %s, %d separated faces, %d of %d changes in place, %d Newton iterations "
              "in %d steps" % (solver, ranks, s["status"], s["topology"]["separated_faces"], s["topology"]["in_place"],
                               s["topology"]["events"], s["solver"]["nonlinear_iterations"], s["steps"]))
        if s["status"] != "ok" or s["topology"]["separated_faces"] != 16 or s["particles"] != 350:
            fail("alpha2 with %s did not cut the bar through" % solver)
        if s["topology"]["in_place"] != s["topology"]["events"]:
            fail("alpha2 with %s did not apply the cuts in place" % solver)
    integrators = (("alpha2", ["-ts_type", "alpha2", "-ts_dt", "0.002"], 1e-9),
                   ("bdf", ["-ts_type", "bdf", "-ts_dt", "0.001", "-ts_adapt_type", "none"], 1e-9),
                   ("rk", ["-ts_type", "rk", "-ts_dt", "5e-5", "-ts_adapt_type", "none"], 0),
                   ("basicsymplectic", ["-ts_type", "basicsymplectic"], 0),
                   ("verlet with stiffness damping", ["-ts_type", "verlet", "-damping_stiffness", "1e-4"], 1e-12))
    for name, options, tolerance in integrators:
        directories = []
        for in_place in ("true", "false"):
            directory = os.path.join(work, "integrator-%s-%s" % (name.split()[0] + str(len(options)), in_place))
            run(mpiexec, mss, 2, scene, directory, options + ["-ts_max_time", "0.2", "-topology_in_place", in_place])
            directories.append(directory)
        t = summary(directories[0])["topology"]
        if t["in_place"] != t["events"] or t["cut_faces"] != 16 or summary(directories[1])["topology"]["in_place"]:
            fail("%s: %d of %d cuts applied in place" % (name, t["in_place"], t["events"]))
        difference, bitwise = compare(directories[0], directories[1], 0.003,
                                      "cut bar with %s, in place vs set up anew" % name, max(tolerance, 1e-12))
        if tolerance == 0 and not bitwise:
            fail("%s in place differs from the run set up anew at each cut" % name)


def check_large_cut(mpiexec, mss, work):
    """The cut bar at a tenth of its cell size (203,401 particles at 1 rank: Verlet's pass by
    streaming stores, with one 1/m per particle), cut through in 0.002 s: every cut in place
    (each new particle's 1/m updated where the cut made it) bitwise the run set up anew at each
    cut."""
    scene = os.path.join(SCENES, "cut_bar.yaml")
    options = ["-lattice_cells", "120,40,40", "-lattice_spacing", "0.0005", "-tool_blade_path",
               "0,0.03125,0.01,0.025; 0.002,0.03125,0.01,0.025; 0.004,0.03125,0.01,-0.005; 1,0.03125,0.01,-0.005",
               "-ts_max_time", "0.005", "-output_interval", "0"]
    directories = []
    for in_place in ("true", "false"):
        directory = os.path.join(work, "large-cut-%s" % in_place)
        run(mpiexec, mss, 1, scene, directory, options + ["-topology_in_place", in_place])
        directories.append(directory)
    t = summary(directories[0])["topology"]
    if t["in_place"] != t["events"] or t["events"] == 0 or summary(directories[1])["topology"]["in_place"]:
        fail("large cut bar: %d of %d cuts applied in place" % (t["in_place"], t["events"]))
    difference, bitwise = compare(directories[0], directories[1], 0.0003, "large cut bar, in place vs set up anew")
    if not bitwise:
        fail("large cut bar in place differs from the run set up anew at each cut")


def check_restart(mpiexec, mss, work):
    scene = os.path.join(SCENES, "cut_bar.yaml")
    continuous = os.path.join(work, "restart-continuous")
    run(mpiexec, mss, 2, scene, continuous, ["-checkpoint_interval", "0.025", "-checkpoint_keep", "20"])
    checkpoint = "checkpoint-%019d.h5" % 354  # t = 0.125: the blade halfway through the bar
    if not os.path.exists(os.path.join(continuous, checkpoint)):
        fail("no checkpoint %s" % checkpoint)
    for ranks in (2, 1, 4):
        directory = os.path.join(work, "restart-%d" % ranks)
        restart_copy(mpiexec, mss, ranks, continuous, checkpoint, directory)
        _, bitwise = compare(continuous, directory, 0.003, "restart at %d ranks" % ranks)
        if ranks == 2 and not bitwise:
            fail("the restart at the same rank count is not bitwise")
        if summary(directory)["topology"]["separated_faces"] != 16:
            fail("the restart did not finish the cut")
    with open(os.path.join(continuous, "frames.xdmf")) as f:
        index = f.read()
    with open(os.path.join(work, "restart-2", "frames.xdmf")) as f:
        if f.read() != index:
            fail("the restart's frames.xdmf differs from the continuous run's")
    meshes = sorted(set(part.split(":")[0] for part in index.split("frames/mesh")[1:]))
    print("restart: frames in %d meshes" % len(meshes))
    if len(meshes) < 2 or "separated_faces" not in index:
        fail("frames.xdmf should use a mesh per topology and show the separated faces")


def check_resection(mpiexec, mss, work):
    scene = os.path.join(SCENES, "resection.yaml")
    directories = run_at(mpiexec, mss, work, "resection", (1, 2), [])
    s = summary(directories[0])
    cell_weight = 1000 * 0.005**3 * 9.81
    removed = s["topology"]["removed_cells"]
    rows = history(directories[0])
    before = float([r for r in rows if float(r["time"]) <= 0.3][-1]["z0_reaction_z"])
    after = float(rows[-1]["z0_reaction_z"])
    print("resection: %d cells removed; base reaction %.5g N before (weight %.5g), %.5g N after (weight %.5g)"
          % (removed, before, 800 * cell_weight, after, (800 - removed) * cell_weight))
    if removed <= 0 or s["cells"] != 800 - removed:
        fail("the summary does not count the removed cells")
    if abs(before / (800 * cell_weight) - 1) > 5e-3 or abs(after / ((800 - removed) * cell_weight) - 1) > 5e-3:
        fail("the base reaction is not the weight of the cells present")
    compare(directories[0], directories[1], 1e-3, "resection 1 vs 2 ranks")
    check_resection_in_place(mpiexec, mss, work, scene, directories[1], removed)
    # restart (implicit_volume, the default here) from the checkpoint of the removal's step: the
    # checkpoint is written before the step's change, the restart applies it before its first step
    # (and the run sets the system up anew there, as the restart does)
    continuous = os.path.join(work, "resection-checkpoints")
    run(mpiexec, mss, 2, scene, continuous, ["-checkpoint_interval", "0.1", "-checkpoint_keep", "10"])
    checkpoints = sorted(name for name in os.listdir(continuous) if name.startswith("checkpoint-"))
    directory = os.path.join(work, "resection-restart")
    restart_copy(mpiexec, mss, 2, continuous, checkpoints[2], directory)
    _, bitwise = compare(continuous, directory, 1e-3, "resection restart at the removal's step")
    if not bitwise or summary(directory)["topology"]["removed_cells"] != removed:
        fail("the resection restart differs from the continuous run")


def check_resection_in_place(mpiexec, mss, work, scene, in_place, removed):
    """The resection applied in place (the run's default, here at 2 ranks with implicit_volume, and
    with verlet) against the same run setting the system up anew at the removal
    (topology_in_place false): within 1e-10. A run with checkpoints before and after the removal
    sets up anew at the checkpoint after it (a restart would not build the batches the edits
    made); restarts from either checkpoint end bit for bit where it ends."""
    t = summary(in_place)["topology"]
    if t["in_place"] != 1 or t["removed_cells"] != removed:
        fail("the resection was not applied in place")
    for integrator in ("implicit_volume", "verlet"):
        options = ["-ts_type", integrator]
        edited = os.path.join(work, "resection-in-place-" + integrator)
        rebuilt = os.path.join(work, "resection-set-up-anew-" + integrator)
        run(mpiexec, mss, 2, scene, edited, options)
        run(mpiexec, mss, 2, scene, rebuilt, options + ["-topology_in_place", "false"])
        if summary(edited)["topology"]["in_place"] != 1 or summary(rebuilt)["topology"]["in_place"] != 0:
            fail("-topology_in_place false should set the system up anew at the removal")
        compare(edited, rebuilt, 1e-3, "resection with %s in place vs set up anew" % integrator)
    across = os.path.join(work, "resection-across")
    run(mpiexec, mss, 2, scene, across, ["-checkpoint_interval", "0.25", "-checkpoint_keep", "10"])
    t = summary(across)["topology"]
    print("resection across checkpoints: %d in place, %d set-up(s) at a checkpoint in %.4f s" %
          (t["in_place"], t["checkpoint_setups"], t["checkpoint_setup_seconds"]))
    if t["in_place"] != 1 or t["checkpoint_setups"] != 1:
        fail("the run should remove in place and set up anew at the next checkpoint")
    compare(in_place, across, 1e-3, "resection with and without checkpoints")
    checkpoints = sorted(name for name in os.listdir(across) if name.startswith("checkpoint-"))
    for checkpoint in checkpoints[:2]:  # t = 0.25 (before the removal) and 0.5 (after it)
        directory = os.path.join(work, "resection-restart-" + checkpoint)
        restart_copy(mpiexec, mss, 2, across, checkpoint, directory)
        _, bitwise = compare(across, directory, 1e-3, "resection restart from " + checkpoint)
        if not bitwise:
            fail("the restart from %s differs from the continuous run" % checkpoint)


def check_resection_across_cut(mpiexec, mss, work):
    """Cells removed across the cut of the cut bar (at t = 0.2 s, at the top of the cut plane): the
    particles at the cut's points change (a group of cells loses its lowest cell, and the two sides
    swap ids at a point), applied in place under Verlet, implicit_volume and alpha2, within 1e-10
    of the same runs set up anew at each change, at 2 ranks."""
    scene = os.path.join(SCENES, "cut_bar.yaml")
    options = ["-removes", "notch", "-remove_notch_time", "0.2", "-remove_notch_shape", "box",
               "-remove_notch_half_extents", "0.004,0.004,0.004", "-remove_notch_position", "0.031,0.01,0.02",
               "-ts_max_time", "0.3"]
    for integrator in ("verlet", "implicit_volume", "alpha2"):
        directories = []
        for in_place in ("true", "false"):
            directory = os.path.join(work, "resection-across-cut-%s-%s" % (integrator, in_place))
            run(mpiexec, mss, 2, scene, directory, options + ["-ts_type", integrator, "-topology_in_place", in_place])
            directories.append(directory)
        t = summary(directories[0])["topology"]
        if t["in_place"] != t["events"] or t["removed_cells"] == 0:
            fail("%s: the removal across the cut was not applied in place" % integrator)
        compare(directories[0], directories[1], 0.003,
                "removal across the cut with %s, in place vs set up anew" % integrator)


def check_static_resection(mpiexec, mss, work):
    """A static resection (runs/topology/resection_static.yaml): after the load step at half the load
    the pocket is removed and the equilibrium solved again; the base reaction is half, then all of
    the weight of the cells left (1e-6); 1 and 2 ranks agree within 1e-10."""
    directories = run_at(mpiexec, mss, work, "resection_static", (1, 2), [])
    s = summary(directories[0])
    rows = history(directories[0])
    weight = s["cells"] * 1000 * 0.005**3 * 9.81
    reactions = {float(r["time"]): float(r["z0_reaction_z"]) for r in rows}
    print("static resection: %d cells left; base reaction %.6g N at load 0.5, %.6g N at 1 (weight %.6g N)" %
          (s["cells"], reactions[0.5], reactions[1.0], weight))
    if s["status"] != "ok" or s["cells"] != 744 or abs(reactions[1.0] / weight - 1) > 1e-6 or \
            abs(reactions[0.5] / (0.5 * weight) - 1) > 1e-6:
        fail("the static resection's reactions are not the weight of the cells left")
    if s["topology"]["in_place"] != 1:
        fail("the static resection was not applied in place")
    compare(directories[0], directories[1], 1e-3, "static resection 1 vs 2 ranks")


def check_rebalance(mpiexec, mss, work):
    """A resection that unbalances the ranks (tests/scenes/rebalance_block.yaml): at 2 ranks the
    lattice is partitioned anew (one rebalance, the ranks then within 10 %); a cut that does not
    unbalance them keeps the partition (the cut bar: no rebalance). A restart after the rebalance
    (from the partition saved in the checkpoint) is bitwise; 1 and 2 ranks agree within 1e-10."""
    scene = os.path.join(ROOT, "tests", "scenes", "rebalance_block.yaml")
    continuous = os.path.join(work, "rebalance-2")
    run(mpiexec, mss, 2, scene, continuous, ["-checkpoint_interval", "0.05", "-checkpoint_keep", "10"])
    single = os.path.join(work, "rebalance-1")
    run(mpiexec, mss, 1, scene, single, [])
    s = summary(continuous)
    t, partition = s["topology"], s["partition"]
    print("rebalance: %d cells removed, %d rebalance(s) in %.4f s; cells per rank max %d mean %g" %
          (t["removed_cells"], t["rebalances"], t["rebalance_seconds"], partition["cells_per_rank_max"],
           partition["cells_per_rank_mean"]))
    if t["rebalances"] != 1 or partition["cells_per_rank_max"] > 1.1 * partition["cells_per_rank_mean"]:
        fail("the unbalancing resection did not rebalance the ranks")
    if summary(os.path.join(work, "cut_bar-2"))["topology"]["rebalances"] != 0:
        fail("the cut (no cell removed) should keep the partition")
    compare(single, continuous, 1e-3, "rebalance 1 vs 2 ranks")
    checkpoints = sorted(name for name in os.listdir(continuous) if name.startswith("checkpoint-"))
    directory = os.path.join(work, "rebalance-restart")
    restart_copy(mpiexec, mss, 2, continuous, checkpoints[3], directory)  # t = 0.2, after the rebalance
    _, bitwise = compare(continuous, directory, 1e-3, "restart after the rebalance")
    if not bitwise:
        fail("the restart after a rebalance is not bitwise")


def check_labels(mpiexec, mss, work):
    """A resection in a label map (tests/scenes/labels_block.yaml, labels 1, 3 and an inclusion of
    label 7) that removes the inclusion: the summary counts each label's cells left, label 7 has
    none and no V/V0 (null), and nothing else is non-finite."""
    labels = np.ones((8, 4, 4), dtype=np.uint16)
    labels[4:, :, :] = 3
    labels[2:4, 1:3, 1:3] = 7
    label_file = os.path.join(work, "labels.h5")
    with h5py.File(label_file, "w") as f:
        f["labels"] = labels
    directory = os.path.join(work, "labels")
    run(mpiexec, mss, 2, os.path.join(ROOT, "tests", "scenes", "labels_block.yaml"), directory,
        ["-lattice_labels", label_file, "-checkpoint_interval", "0", "-removes", "inclusion",
         "-remove_inclusion_time", "0.02", "-remove_inclusion_shape", "box",
         "-remove_inclusion_half_extents", "0.0101,0.0101,0.0101", "-remove_inclusion_position", "0.03,0.02,0.02"])
    s = summary(directory)
    cells = {label: value["cells"] for label, value in s["labels"].items()}
    print("labels after the resection: cells %s, label 7 minimum V/V0 %s" %
          (cells, s["labels"]["7"]["minimum_volume_ratio"]))
    if cells != {"1": 56, "3": 64, "7": 0} or s["labels"]["7"]["minimum_volume_ratio"] is not None:
        fail("the label summary after the resection is wrong")


def check_tearing(mpiexec, mss, work):
    for name in ("tear_strip", "tear_strip_static"):
        directories = run_at(mpiexec, mss, work, name, (1, 2), [])
        s = summary(directories[0])
        print("%s: %d faces torn in %d events, %d in place" % (name, s["topology"]["torn_faces"],
                                                                s["topology"]["events"], s["topology"]["in_place"]))
        if s["status"] != "ok" or s["topology"]["torn_faces"] != 9:
            fail("%s: the tear should run through the 9 rows below the notch" % name)
        if s["topology"]["in_place"] != s["topology"]["events"]:
            fail("%s: the tears were not applied in place" % name)
        # mesh 1: the notch; mesh 2: the first tear
        with h5py.File(os.path.join(directories[0], "frames", "mesh-2.h5"), "r") as f:
            first = f["separated_face_id"][...]
        nx = 24
        cells = [(int(face // 3) % nx, int(face // 3) // nx, int(face % 3)) for face in first]
        print("%s: first torn face(s) (low cell i, k, axis): %s" % (name, cells))
        if cells != [(11, 8, 0)] and cells != [(10, 8, 0)]:
            fail("%s: the tear did not start at the notch's root" % name)
        compare(directories[0], directories[1], 0.012, "%s 1 vs 2 ranks" % name)
        if summary(directories[1])["topology"]["torn_faces"] != 9:
            fail("%s: the ranks tore differently" % name)


def live_run(mpiexec, mss, ranks, scene, directory, tool, client_options, options):
    """Runs a scene whose tool takes its targets from runs/tools/tool_client.py; its summary."""
    socket_path = os.path.join("/tmp", "mss-%s-%d-%d.sock" % (os.path.basename(directory), os.getpid(), ranks))
    client = subprocess.Popen([sys.executable, os.path.join(ROOT, "runs", "tools", "tool_client.py"), "--socket",
                               socket_path, "--output", directory + "-forces.csv"] + client_options,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        run(mpiexec, mss, ranks, scene, directory, ["-tool_%s_input" % tool, socket_path] + options)
        out, err = client.communicate(timeout=60)
    finally:
        if client.poll() is None:
            client.kill()
    if client.returncode != 0:
        fail("tool_client.py: %s %s" % (out, err))
    return summary(directory)


def check_live_loop(mpiexec, mss, work):
    """The live loop goes on across a change: a corner of the tissue sample is resected at 0.05 s
    while runs/tools/tool_client.py drives the probe; all 150 samples are answered."""
    s = live_run(mpiexec, mss, 2, os.path.join(ROOT, "runs", "tools", "live_probe.yaml"),
                 os.path.join(work, "live"), "probe", ["--start", "0.05,0.05,0.1201", "--period", "0.2"],
                 ["-ts_max_time", "0.15", "-removes", "corner", "-remove_corner_time", "0.05", "-remove_corner_shape",
                  "box", "-remove_corner_half_extents", "0.02,0.02,0.02", "-remove_corner_position", "0.01,0.01,0.09"])
    t = s["topology"]
    print("live loop across a resection: %d samples, %d cells removed, %s in %.4f s" %
          (s["tools"]["probe"]["samples"], t["removed_cells"], "in place" if t["in_place"] else "set up anew",
           t["in_place_seconds"] + t["rebuild_seconds"]))
    if s["tools"]["probe"]["samples"] != 150 or s["topology"]["removed_cells"] != 27:
        fail("the live loop did not go on across the resection")


def check_live_incision(mpiexec, mss, work):
    """A live blade (runs/topology/live_incision.yaml): tool_client.py presses it 2 cm into the tissue
    sample and drives it along a circle; every sample is answered, the blade cuts a circular
    incision (32 faces), and 1 and 2 ranks cut the same faces and agree within 1e-10 (the lockstep
    protocol makes the run reproducible)."""
    directories = []
    for ranks in (1, 2):
        directory = os.path.join(work, "incision-%d" % ranks)
        s = live_run(mpiexec, mss, ranks, os.path.join(SCENES, "live_incision.yaml"), directory, "blade",
                     ["--start", "0.05,0.05,0.12", "--radius", "0.02", "--depth", "0.02", "--descent", "0.05",
                      "--period", "0.2"], [])
        print("live incision at %d ranks: %d samples, %d faces cut in %d changes" %
              (ranks, s["tools"]["blade"]["samples"], s["topology"]["cut_faces"], s["topology"]["events"]))
        if s["tools"]["blade"]["samples"] != 250 or s["topology"]["cut_faces"] != 32:
            fail("the live blade did not cut its incision")
        directories.append(directory)
    compare(directories[0], directories[1], 0.02, "live incision 1 vs 2 ranks")


def check_bad_input(mpiexec, mss, work):
    cases = [
        (["-remove_pocket_position", "1,1,1"], "remove_pocket"),
        (["-remove_pocket_radius", "-1"], "remove_pocket_radius"),
        (["-remove_pocket_radius", "1"], "remove_NAME regions"),
        (["-remove_pocket_shape", "cone"], "remove_pocket_shape"),
        (["-material_tear_strain", "0"], "material_tear_strain"),
        (["-material_tear_strain", "-0.1"], "material_tear_strain"),
        (["-topology_in_place", "maybe"], "topology_in_place"),
        (["-linear_solver", "cell_multigrid"], "linear_solver"),
        (["-tools", "knife", "-tool_knife_shape", "sphere", "-tool_knife_radius", "0.001",
          "-tool_knife_position", "0.1,0.1,0.1", "-tool_knife_cuts", "true"], "tool_knife_cuts"),
    ]
    scene = os.path.join(SCENES, "resection.yaml")
    for options, name in cases:
        result = run(mpiexec, mss, 1, scene, os.path.join(work, "bad"), options + ["-ts_max_time", "0.001"],
                     check=False)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        if result.returncode != 2 or not lines or name not in result.stderr:
            fail("%s: exit %d, stderr %r" % (" ".join(options), result.returncode, result.stderr))
        print("bad input %s: %s" % (" ".join(options), lines[0]))


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    mpiexec, mss, work = sys.argv[1:]
    os.makedirs(work, exist_ok=True)
    check_cut_bar(mpiexec, mss, work)
    check_cut_under_probe(mpiexec, mss, work)
    check_fragment(mpiexec, mss, work)
    check_implicit(mpiexec, mss, work)
    check_large_cut(mpiexec, mss, work)
    check_restart(mpiexec, mss, work)
    check_resection(mpiexec, mss, work)
    check_resection_across_cut(mpiexec, mss, work)
    check_static_resection(mpiexec, mss, work)
    check_rebalance(mpiexec, mss, work)
    check_labels(mpiexec, mss, work)
    check_tearing(mpiexec, mss, work)
    check_live_loop(mpiexec, mss, work)
    check_live_incision(mpiexec, mss, work)
    check_bad_input(mpiexec, mss, work)
    print("topology checks passed")


if __name__ == "__main__":
    main()
