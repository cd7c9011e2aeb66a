#!/usr/bin/python3
"""What topology changes cost against a time step, on a block of about 10^6 particles (99^3 cells,
h = 1 mm, E = 20 kPa, nu = 0.3, z0 fixed, Verlet at a fixed step):

  - plain: no topology options, the loop seconds per step;
  - cut: a blade (30 mm across y) enters the top face at x = 49.25 mm and moves down 0.6 h per step
    for the run's steps; the cost per step of finding the cut faces (detect_seconds / steps) and of
    one change applied in place (in_place_seconds / in_place: spare slots take the new particles,
    the batches, masses and conditions change where the cut reached), against the same run with
    -topology_in_place false (rebuild_seconds / events: the system set up anew on the kept
    partition, the state moved to it);
  - idle blade: the same blade moving up from above the block, never cutting: what a change's
    whole cost (the cut run's loop time beyond this run's, less the finding) is measured against;
  - tearing: material_tear_strain 0.5, which no face reaches: the cost per step of checking;
  - resection (--parts resection): at the first step a ball of radius 10 mm at the block's centre
    is removed (the ranks stay balanced): applied in place (in_place_seconds: the local cells'
    arrays close up, the particles without a cell are dropped, the batches change where the
    removal reached), against the same run with -topology_in_place false (rebuild_seconds); then
    the octant x, y, z < 49.5 mm: at 2 ranks one rank loses a quarter of its cells and the other
    none, so the system is set up anew and the cells left partitioned anew (a rebalance); at 1
    rank it is applied in place. A removal's whole cost is its run's loop time beyond that of the
    same scene with the removal due after the run's end.

Then the same cost at the size of a tissue sample (runs/benchmarks/tissue_sample.yaml: 10^3 cells of
1 cm, E = 20 kPa, nu = 0.4999, its default integrator, implicit_volume): a blade 4 cm across y
moves down through the top at x = 4.95 cm, 1 cm per 6 steps, cutting the faces x = 5 cm as it
goes; one change's cost (rebuild_seconds / events) against the loop seconds per step without it.

Each at the --ranks given (mpiexec -n R). Prints; asserts nothing.

  runs/benchmarks/topology_events.py --mss build/mss --mpiexec "mpirun" --ranks 1,2
"""
import argparse
import json
import os
import shlex
import subprocess
import sys

H = 0.001
DT = 1e-6


def run(args, ranks, options, directory, scene=None):
    """The block of 10^6 particles with `options`, or `scene` (a list of options) instead."""
    block = ["-lattice_cells", "99,99,99", "-lattice_spacing", str(H), "-material_E", "20000", "-material_nu", "0.3",
             "-bc_z0", "fixed", "-ts_type", "verlet", "-ts_dt", str(DT), "-ts_max_time", str(args.steps * DT)]
    command = shlex.split(args.mpiexec) + ["-n", str(ranks), args.mss, "run"] + (scene or block) + [
        "-output_dir", directory, "-output_overwrite", "true", "-progress_interval", "0"] + options
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit("FAILED: %s\n%s%s" % (" ".join(command), result.stdout, result.stderr))
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mss", default="build/mss")
    parser.add_argument("--mpiexec", default="mpirun")
    parser.add_argument("--ranks", default="1,2")
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--work", default="output/benchmark-topology")
    parser.add_argument("--parts", default="block,resection,sizes,tissue",
                        help="block (a cut on 10^6 particles), resection (two on 10^6 particles), sizes (one cut "
                             "on three lattices), tissue (the sample)")
    args = parser.parse_args()
    if "block" in args.parts.split(","):
        block(args)
    if "resection" in args.parts.split(","):
        resection(args)
    if "sizes" in args.parts.split(","):
        sizes(args)
    if "tissue" in args.parts.split(","):
        tissue_sample(args)


def block(args):
    """The block of 10^6 particles: a cut, the tearing check, against a step."""
    top = 99 * H
    speed = 0.6 * H / DT  # the blade moves 0.6 h per step
    blade = ["-tools", "blade", "-tool_blade_shape", "capsule", "-tool_blade_radius", "1e-4",
             "-tool_blade_length", "0.03", "-tool_blade_axis", "0,1,0",
             "-tool_blade_position", "%.6g,%.6g,%.6g" % (49.25 * H, 49.5 * H, top + 0.5 * H),
             "-tool_blade_velocity", "0,0,%.6g" % -speed, "-tool_blade_cuts", "true"]
    # the same blade moving up from above the block: it never cuts, the run pays for the blade alone
    idle_blade = blade[:-4] + ["-tool_blade_velocity", "0,0,%.6g" % speed, "-tool_blade_cuts", "true"]
    print("block of 99^3 cells (1,000,000 particles), Verlet, %d steps" % args.steps)
    for ranks in [int(r) for r in args.ranks.split(",")]:
        plain = run(args, ranks, [], os.path.join(args.work, "plain-%d" % ranks))
        cut = run(args, ranks, blade, os.path.join(args.work, "cut-%d" % ranks))
        idle = run(args, ranks, idle_blade, os.path.join(args.work, "idle-blade-%d" % ranks))
        rebuilt = run(args, ranks, blade + ["-topology_in_place", "false"], os.path.join(args.work, "cut-rebuilt-%d" % ranks))
        tearing = run(args, ranks, ["-material_tear_strain", "0.5"], os.path.join(args.work, "tearing-%d" % ranks))
        step = plain["loop_seconds"] / plain["steps"]
        t, b = cut["topology"], rebuilt["topology"]
        print("%d rank(s): time step %.4g s" % (ranks, step))
        detect = t["detect_seconds"] / cut["steps"]
        print("  finding the cut faces: %.4g s per step (%.3f steps)" % (detect, detect / step))
        in_place = t["in_place_seconds"] / max(t["in_place"], 1)
        blade_step = idle["loop_seconds"] / idle["steps"]
        whole = (cut["loop_seconds"] - idle["loop_seconds"] - t["detect_seconds"] + idle["topology"]["detect_seconds"]
                 ) / max(t["events"], 1)
        print("  a step with the blade in the scene, not cutting: %.4g s (%.3f steps)" % (blade_step, blade_step / step))
        print("  a cut applied in place (%d of %d changes, %d faces): %.4g s (%.4f steps); its whole cost (the "
              "cut run's loop time beyond the idle blade's, less the finding, per change): %.4g s (%.3f steps)" % (
                  t["in_place"], t["events"], t["cut_faces"], in_place, in_place / step, whole, whole / step))
        rebuild = b["rebuild_seconds"] / max(b["events"], 1)
        whole_rebuilt = (rebuilt["loop_seconds"] - idle["loop_seconds"] - b["detect_seconds"] +
                         idle["topology"]["detect_seconds"]) / max(b["events"], 1)
        print("  the same cut set up anew (topology_in_place false, %d changes): %.4g s (%.2f steps); whole cost "
              "%.4g s (%.2f steps)" % (b["events"], rebuild, rebuild / step, whole_rebuilt, whole_rebuilt / step))
        tear_check = tearing["topology"]["detect_seconds"] / tearing["steps"]
        print("  checking for tears (material_tear_strain 0.5, none tears): %.4g s per step (%.2f steps)" %
              (tear_check, tear_check / step))


def resection(args):
    """The block of 10^6 particles: a ball removed in place and set up anew, an octant, against a step."""
    centre = "%.6g,%.6g,%.6g" % (49.5 * H, 49.5 * H, 49.5 * H)
    ball = ["-removes", "ball", "-remove_ball_time", "0", "-remove_ball_shape", "sphere", "-remove_ball_radius",
            "%.6g" % (10 * H), "-remove_ball_position", centre]
    # the octant x, y, z < 49.5 h: whichever axis METIS cuts the cube across at 2 ranks, one rank
    # loses a quarter of its cells and the other none (14 % above the mean after it)
    half = 24.75 * H
    octant = ["-removes", "octant", "-remove_octant_time", "0", "-remove_octant_shape", "box",
              "-remove_octant_half_extents", "%.6g,%.6g,%.6g" % (half, half, half),
              "-remove_octant_position", "%.6g,%.6g,%.6g" % (half, half, half)]
    print("block of 99^3 cells (1,000,000 particles), Verlet, %d steps: resections" % args.steps)
    for ranks in [int(r) for r in args.ranks.split(",")]:
        plain = run(args, ranks, [], os.path.join(args.work, "plain-%d" % ranks))
        step = plain["loop_seconds"] / plain["steps"]
        print("%d rank(s): time step %.4g s" % (ranks, step))
        for name, options in (("a ball of radius 10 mm", ball), ("the octant", octant)):
            # the same removal due after the run's end: the scene's cost without the change
            later = options[:3] + ["%.6g" % (2 * args.steps * DT)] + options[4:]
            idle = run(args, ranks, later, os.path.join(args.work, "resection-%s-idle-%d" % (options[1], ranks)))
            for in_place in ("true", "false"):
                directory = os.path.join(args.work, "resection-%s-%s-%d" % (options[1], in_place, ranks))
                removed = run(args, ranks, options + ["-topology_in_place", in_place], directory)
                r = removed["topology"]
                seconds = (r["in_place_seconds"] + r["rebuild_seconds"]) / max(r["events"], 1)
                how = "in place" if r["in_place"] else "set up anew" + (", partitioned anew" if r["rebalances"] else "")
                whole = (removed["loop_seconds"] - idle["loop_seconds"]) / max(r["events"], 1)
                print("  %s (%d cells, topology_in_place %s): %s in %.4g s (%.3f steps); the run's loop beyond that "
                      "of the same removal due after the end %.4g s (%.2f steps); cells per rank max / mean after "
                      "it %.3f" % (
                          name, r["removed_cells"], in_place, how, seconds, seconds / step, whole, whole / step,
                          removed["partition"]["cells_per_rank_max"] / removed["partition"]["cells_per_rank_mean"]))


def sizes(args):
    """The same cut (a 30 mm blade moving down 0.6 h per step through the top of the block's middle)
    on blocks of 49^3, 99^3 and 149^3 cells at one rank: a change applied in place against a step."""
    print("one rank, the blade cutting down through blocks of three sizes for %d steps, Verlet:" % args.steps)
    print("%8s  %10s  %12s  %8s  %8s  %18s  %10s" % ("cells", "particles", "step (s)", "changes", "faces",
                                                     "in place (ms)", "steps"))
    for n in (49, 99, 149):
        blade = ["-lattice_cells", "%d,%d,%d" % (n, n, n), "-tools", "blade", "-tool_blade_shape", "capsule",
                 "-tool_blade_radius", "1e-4", "-tool_blade_length", "0.03", "-tool_blade_axis", "0,1,0",
                 "-tool_blade_position", "%.6g,%.6g,%.6g" % ((n // 2 + 0.25) * H, 0.5 * n * H, (n + 0.5) * H),
                 "-tool_blade_velocity", "0,0,%.6g" % (-0.6 * H / DT), "-tool_blade_cuts", "true"]
        s = run(args, 1, blade, os.path.join(args.work, "size-%d" % n))
        t = s["topology"]
        step = s["loop_seconds"] / s["steps"]
        change = t["in_place_seconds"] / max(t["in_place"], 1)
        print("%8s  %10d  %12.4g  %8d  %8d  %18.3f  %10.4f" % ("%d^3" % n, s["particles"], step, t["in_place"],
                                                             t["cut_faces"], 1e3 * change, change / step))


def tissue_sample(args):
    """A blade cutting the 1,000-cell tissue sample: one change against a step."""
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    scene = [os.path.join(root, "runs", "benchmarks", "tissue_sample.yaml"), "-ts_max_time", "0.15"]
    probe = run(args, 1, ["-ts_max_steps", "1"], os.path.join(args.work, "tissue-probe"), scene)
    dt = probe["dt"]
    blade = ["-tools", "blade", "-tool_blade_shape", "capsule", "-tool_blade_radius", "0.001",
             "-tool_blade_length", "0.04", "-tool_blade_axis", "0,1,0", "-tool_blade_position", "0.0495,0.05,0.105",
             "-tool_blade_velocity", "0,0,%.6g" % (-0.01 / (6 * dt)), "-tool_blade_cuts", "true"]
    print("tissue sample (10^3 cells of 1 cm, nu 0.4999, %s, dt %.4g s), 0.15 s simulated" %
          (probe["integrator"], dt))
    print("%5s  %10s  %22s  %22s  %22s  %22s  %8s" % ("ranks", "step (ms)", "in place (ms, steps)",
                                                     "whole cost (ms, steps)", "set up anew (ms, steps)",
                                                     "whole cost (ms, steps)", "changes"))
    for ranks in [int(r) for r in args.ranks.split(",")]:
        plain = run(args, ranks, [], os.path.join(args.work, "tissue-plain-%d" % ranks), scene)
        step = plain["loop_seconds"] / plain["steps"]
        columns = []
        for in_place in ("true", "false"):
            cut = run(args, ranks, blade + ["-topology_in_place", in_place],
                      os.path.join(args.work, "tissue-cut-%s-%d" % (in_place, ranks)), scene)
            t = cut["topology"]
            change = (t["in_place_seconds"] if in_place == "true" else t["rebuild_seconds"]) / max(t["events"], 1)
            # the cut run's loop beyond the plain run's, less the finding, per change: the change
            # and the pressure system of implicit_volume factored anew
            whole = (cut["loop_seconds"] - plain["loop_seconds"] - t["detect_seconds"]) / max(t["events"], 1)
            columns += ["%.3g (%.1f)" % (1e3 * change, change / step), "%.3g (%.1f)" % (1e3 * whole, whole / step)]
        print("%5d  %10.4g  %22s  %22s  %22s  %22s  %8d" % ((ranks, 1e3 * step) + tuple(columns) + (t["events"],)))


if __name__ == "__main__":
    main()
