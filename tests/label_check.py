#!/usr/bin/python3
"""Label maps and per-label materials, for CTest (labels):

    label_check.py MPIEXEC MSS WORKDIR

1. Against CalculiX (references stored by runs/validation/heterogeneous.py --store tests/data):
   the layered column (same and different nu) and the stiff inclusion in a nearly incompressible
   block, at the stored resolution; and the inclusion without its own material misses the
   reference (so that the comparison sees the materials).
2. Rank independence (1, 2, 4 ranks, within 1e-10) of a three-label cantilever with Verlet,
   implicit_volume, alpha2 and a static solve; bitwise restart at 2 ranks and within 1e-10 at 4;
   the cell multigrid agrees with LU on the inclusion at 1 and 2 ranks.
3. Outputs: summary.json labels (cells, volumes), history.csv volume_label_L summing to volume,
   the frames' cell field `label`.
4. NIfTI: axes from the affine (LAS -> RAS), units (mm, m), gzip, NIfTI-2, resampling onto
   lattice_spacing (the label at each cell centre), non-cubic voxels refused without
   lattice_spacing; the image's cells carry the image's labels, read back from the frames.
5. Bad input: one line on stderr and exit 2 for malformed files and label materials; a warning
   for the material of an absent label.
6. The anatomy scene (runs/labels) from python3-nibabel's test image, shortened, at 2 ranks.
"""
import csv
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, os.path.join(ROOT, "runs", "validation"))

from run_checks import checkpoints_in, compare_final, rank_independence, read_final, restart, run  # noqa: E402
from mss_tools import cases  # noqa: E402

import heterogeneous  # noqa: E402

SCENE = os.path.join(HERE, "scenes", "labels_block.yaml")
STATIC_SCENE = os.path.join(HERE, "scenes", "labels_static.yaml")
failures = 0


def check(ok, text):
    global failures
    failures += not ok
    print("%s %s" % ("ok  " if ok else "FAIL", text))
    sys.stdout.flush()


def summary_of(directory):
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def validation(mss, workdir):
    # measured (2026-12-15): reaction 6.2e-4, 3.8e-4, 7.1e-2; field 3.3e-3, 2.1e-3, 2.0e-2
    bounds = {"layered_same_nu": (2e-3, 1e-2), "layered_nu": (2e-3, 1e-2), "inclusion": (0.1, 0.04)}
    for case in heterogeneous.all_cases():
        reference = cases.StoredField(os.path.join(HERE, "data", "labels_%s.json" % case.name))
        r = reference.record["resolution"]
        directory = os.path.join(workdir, "validation", case.name)
        result, wall = cases.launch(mss, cases.mss_options(case, r) + case.mss_options(r, directory), directory)
        check(result.returncode == 0, "%s: mss runs (%s)" % (case.name, result.stderr.strip()[-200:]))
        if result.returncode != 0:
            continue
        m = cases.metrics(case, cases.MssResult(directory, case, r, wall), reference)
        reaction, field = bounds[case.name]
        check(m["reaction_error"] < reaction and m["field_l2_error"] < field,
              "%s at %s cells vs CalculiX %s: reaction %.2e (< %g), field L2 %.2e (< %g)" % (
                  case.name, "x".join(map(str, case.cells(r))), "x".join(map(str, reference.record["fem_elements"])),
                  m["reaction_error"], reaction, m["field_l2_error"], field))
        if case.name == "inclusion":  # the same block with the inclusion's cells of the matrix material
            case.label_materials[2] = case.label_materials[1]
            directory = os.path.join(workdir, "validation", "inclusion-one-material")
            result, wall = cases.launch(mss, cases.mss_options(case, r) + case.mss_options(r, directory), directory)
            m = cases.metrics(case, cases.MssResult(directory, case, r, wall), reference)
            check(m["reaction_error"] > 0.3, "inclusion with one material misses the reference: reaction %.2e (> 0.3)"
                  % m["reaction_error"])


def write_block_labels(path):
    """The cantilever's label map: 6 x 4 x 4 cells, label 1 for x < 3, 3 beyond, 7 in a block."""
    labels = np.ones((6, 4, 4), dtype=np.uint8)
    labels[3:, :, :] = 3
    labels[2:4, 1:3, 1:3] = 7
    with h5py.File(path, "w") as f:
        f.create_dataset("labels", data=labels)
    return labels


def parallel(mpiexec, mss, workdir):
    labels_file = os.path.join(workdir, "block_labels.h5")
    labels = write_block_labels(labels_file)
    base = ["-lattice_labels", labels_file]
    configurations = [("verlet", ["-ts_type", "verlet", "-checkpoint_interval", "0"]),
                      ("implicit_volume", ["-ts_type", "implicit_volume", "-checkpoint_interval", "0"]),
                      ("alpha2", ["-ts_type", "alpha2", "-ts_dt", "5e-3", "-checkpoint_interval", "0"]),
                      ("static", [])]
    for name, options in configurations:
        print("rank independence, %s:" % name)
        scene = STATIC_SCENE if name == "static" else SCENE
        bad = rank_independence(mpiexec, mss, os.path.join(workdir, "ranks-" + name), scene, base + options)
        check(bad == 0, "three labels, %s: the same results at 1, 2 and 4 ranks" % name)
    summary = summary_of(os.path.join(workdir, "ranks-verlet", "np1"))
    counts = {str(k): int(v) for k, v in zip(*np.unique(labels, return_counts=True))}
    check({k: v["cells"] for k, v in summary["labels"].items()} == counts,
          "summary.json labels.L.cells %s" % counts)
    check(abs(sum(v["volume_final"] for v in summary["labels"].values()) - summary["volume_final"])
          < 1e-12 * summary["volume_final"], "labels' final volumes sum to volume_final")
    check(summary["labels"]["7"]["E"] == 200e3 and summary["labels"]["1"]["nu"] == 0.3
          and summary["labels"]["3"]["nu"] == 0.45, "labels take their own values and material_*'s")
    for name, options in [("verlet", ["-ts_type", "verlet"]), ("implicit_volume", ["-ts_type", "implicit_volume"]),
                          ("alpha2", ["-ts_type", "alpha2", "-ts_dt", "5e-3"])]:
        continuous = os.path.join(workdir, "restart-%s-continuous" % name)
        run(mpiexec, mss, 2, SCENE, continuous, base + options)
        first = os.path.join(continuous, checkpoints_in(continuous)[0])
        same, _, _ = compare_final(continuous, restart_into(mpiexec, mss, 2, first, workdir, name + "-np2"))
        _, dx, dv = compare_final(continuous, restart_into(mpiexec, mss, 4, first, workdir, name + "-np4"))
        check(same and dx < 1e-10 and dv < 1e-8,
              "%s restart from %s: bitwise at 2 ranks: %s; at 4 ranks positions %.1e, velocities %.1e"
              % (name, os.path.basename(first), same, dx, dv))
    # the stable step of the three labels is that of their stiffest material alone
    steps = {}
    for name, options in [("labels", base), ("1", ["-material_nu", "0.3"]), ("3", ["-material_E", "60e3",
                          "-material_density", "1500"]), ("7", ["-material_E", "200e3", "-material_nu", "0.49",
                          "-material_density", "1200"])]:
        directory = os.path.join(workdir, "stable-step-" + name)
        extra = options if name == "labels" else ["-lattice_cells", "6,4,4"] + options
        scene_options = ["-ts_type", "verlet", "-ts_max_steps", "1", "-checkpoint_interval", "0"] + extra
        run(mpiexec, mss, 1, SCENE if name == "labels" else os.path.join(HERE, "scenes", "checkpoint_block.yaml"),
            directory, scene_options)
        steps[name] = summary_of(directory)["stable_dt"]
    check(abs(steps["labels"] - min(steps["1"], steps["3"], steps["7"])) <= 1e-12 * steps["labels"],
          "stable step with three labels %.6e = the smallest of the materials alone (%.6e, %.6e, %.6e)" % (
              steps["labels"], steps["1"], steps["3"], steps["7"]))
    # a restart refuses other labels or materials than its checkpoint's
    first = os.path.join(workdir, "restart-verlet-continuous", checkpoints_in(os.path.join(workdir, "restart-verlet-continuous"))[0])
    changed = restart(mpiexec, mss, 2, first, os.path.join(workdir, "restart-changed"), ["-material_label_7_E", "1e5"],
                      check=False)
    other = labels.copy()
    other[5, 0, 0] = 7
    with h5py.File(labels_file, "w") as f:
        f.create_dataset("labels", data=other)
    relabelled = restart(mpiexec, mss, 2, first, os.path.join(workdir, "restart-relabelled"), check=False)
    write_block_labels(labels_file)
    check(changed.returncode == 2 and "changes the physics" in changed.stderr,
          "a restart with another label material is refused: %s" % changed.stderr.strip().splitlines()[0][:120])
    check(relabelled.returncode == 2 and "other cell labels or materials" in relabelled.stderr,
          "a restart after the label file changed is refused: %s" % relabelled.stderr.strip().splitlines()[0][:120])
    # the cell multigrid (Galerkin coarse levels of the per-cell matrix) against LU
    case = heterogeneous.inclusion()
    directory = os.path.join(workdir, "multigrid-direct")
    options = cases.mss_options(case, 2) + case.mss_options(2, directory)
    cases.launch(mss, options + ["-linear_solver", "direct"], directory)
    reference = read_final(directory)[1]
    for ranks in (1, 2):
        directory = os.path.join(workdir, "multigrid-np%d" % ranks)
        result, _ = cases.launch(mss, options + ["-linear_solver", "cell_multigrid"], directory, ranks, mpiexec)
        difference = np.abs(read_final(directory)[1] - reference).max() / np.abs(reference).max()
        summary = summary_of(directory)
        check(result.returncode == 0 and summary.get("linear_solver") == "cell_multigrid" and difference < 1e-7,
              "inclusion, cell multigrid at %d ranks: %d linear iterations, difference to LU %.1e" % (
                  ranks, summary["solver"]["linear_iterations"], difference))


def restart_into(mpiexec, mss, ranks, checkpoint, workdir, name):
    directory = os.path.join(workdir, "restarted-" + name)
    restart(mpiexec, mss, ranks, checkpoint, directory)
    return directory


def outputs(mpiexec, mss, workdir):
    labels_file = os.path.join(workdir, "block_labels.h5")
    labels = write_block_labels(labels_file)
    directory = os.path.join(workdir, "outputs")
    run(mpiexec, mss, 2, SCENE, directory, ["-lattice_labels", labels_file, "-ts_type", "verlet",
                                            "-checkpoint_interval", "0", "-output_interval", "0.05"])
    with open(os.path.join(directory, "history.csv")) as f:
        rows = list(csv.DictReader(f))
    columns = ["volume_label_1", "volume_label_3", "volume_label_7"]
    ok = all(c in rows[0] for c in columns) and all(
        abs(sum(float(row[c]) for c in columns) - float(row["volume"])) < 1e-12 * float(row["volume"]) for row in rows)
    check(ok, "history.csv volume_label_1|3|7 in every row, summing to volume")
    frame_labels = frame_label_array(directory, labels.shape)
    check(np.array_equal(frame_labels, labels), "the frames' cell field label is the label map")


def frame_label_array(directory, shape):
    frames = os.path.join(directory, "frames")
    with h5py.File(os.path.join(frames, "mesh.h5"), "r") as f:
        cell_ids = f["cell_id"][:]
    last = sorted(n for n in os.listdir(frames) if n.startswith("frame-"))[-1]
    with h5py.File(os.path.join(frames, last), "r") as f:
        values = f["label"][:]
    array = np.zeros(shape, dtype=int)
    nx, ny = shape[0], shape[1]
    array[cell_ids % nx, (cell_ids // nx) % ny, cell_ids // (nx * ny)] = values
    return array


def mss_image(mss, directory, image, extra=(), ranks=1, mpiexec=""):
    """A short static run of a label image; returns (process, summary or None)."""
    options = ["-problem", "static", "-lattice_labels", image, "-bc_z0", "fixed", "-gravity", "0,0,-9.81",
               "-output_interval", "1"] + list(extra)
    result, _ = cases.launch(mss, options, directory, ranks, mpiexec)
    summary = summary_of(directory) if result.returncode == 0 else None
    return result, summary


def nifti(mss, workdir):
    import nibabel
    rng = np.random.default_rng(7)  # seeded: the same images every run
    labels = rng.choice(np.array([0, 1, 2, 5], dtype=np.uint8), size=(5, 4, 6), p=[0.1, 0.5, 0.3, 0.1])
    labels[:, :, 0] = 1  # a bottom layer holds everything
    labels[:, :, 1] = 1
    labels[:, 1:3, :] = np.maximum(labels[:, 1:3, :], 1)  # one connected body
    las = np.diag([-2.0, 2.0, 2.0, 1.0])
    las[:3, 3] = [10, -4, 0]
    materials = ["-material_label_1_E", "2e4", "-material_label_2_E", "5e4", "-material_label_5_E", "1e5"]
    expected_ras = labels[::-1, :, :]
    for name, image_class, extension, units in [("nifti1", nibabel.Nifti1Image, ".nii", "mm"),
                                                ("nifti1-gz", nibabel.Nifti1Image, ".nii.gz", "mm"),
                                                ("nifti2-gz", nibabel.Nifti2Image, ".nii.gz", "mm")]:
        path = os.path.join(workdir, name + extension)
        image = image_class(labels, las)
        image.header.set_xyzt_units(units)
        nibabel.save(image, path)
        directory = os.path.join(workdir, "nifti-" + name)
        result, summary = mss_image(mss, directory, path, materials)
        ok = summary is not None and summary["label_image"]["axes"] == "-i+j+k" and np.allclose(
            summary["label_image"]["voxel_size"], 0.002) and summary["label_image"]["format"] == name.split("-")[0]
        ok = ok and np.array_equal(frame_label_array(directory, labels.shape), expected_ras)
        # the lattice corner is the outer corner of image voxel (4, 0, 0): x = -2 (4.5) + 10 mm, ...
        ok = ok and np.allclose(summary["label_image"]["origin"], [0.001, -0.005, -0.001], atol=1e-12)
        check(ok, "%s%s: LAS voxels of 2 mm -> axes -i+j+k, h = 2 mm, origin (1, -5, -1) mm, the frames' labels are "
                  "the image's in RAS (%s)"
              % (name, extension, result.stderr.strip()[-160:]))
    # metres, an anisotropic image resampled onto lattice_spacing
    path = os.path.join(workdir, "anisotropic.nii.gz")
    image = nibabel.Nifti1Image(labels, np.diag([0.001, 0.001, 0.002, 1.0]))
    image.header.set_xyzt_units("meter")
    nibabel.save(image, path)
    result, _ = mss_image(mss, os.path.join(workdir, "nifti-anisotropic"), path, materials)
    check(result.returncode == 2 and "not cubes" in result.stderr and "lattice_spacing" in result.stderr,
          "non-cubic voxels without lattice_spacing: refused naming lattice_spacing (%s)" % result.stderr.strip()[-120:])
    directory = os.path.join(workdir, "nifti-resampled")
    result, summary = mss_image(mss, directory, path, materials + ["-lattice_spacing", "0.001"])
    expected = np.repeat(labels, 2, axis=2)
    ok = summary is not None and summary["label_image"]["resampled"] and summary["label_image"]["cells"] == [5, 4, 12]
    ok = ok and np.array_equal(frame_label_array(directory, expected.shape), expected)
    check(ok, "1 x 1 x 2 mm voxels (units m) on cells of 1 mm: 5 x 4 x 12 cells, each the label at its centre")


def bad_input(mss, workdir):
    import nibabel
    good = np.ones((3, 3, 3), dtype=np.uint8)
    good[1, 1, 1] = 2
    files = {}

    def save(name, data, slope=None, klass=None):
        image = (klass or nibabel.Nifti1Image)(data, np.eye(4))
        if slope is not None:
            image.header.set_slope_inter(slope, 0)
        path = os.path.join(workdir, name)
        nibabel.save(image, path)
        files[name] = path
        return path

    good_path = save("good.nii.gz", good)
    noise = np.random.default_rng(3).integers(0, 3, size=(24, 24, 24)).astype(np.uint8)  # data beyond the header
    with open(save("large_good.nii.gz", noise), "rb") as f:
        data = f.read()
    with open(os.path.join(workdir, "truncated.nii.gz"), "wb") as f:
        f.write(data[: len(data) // 2])
    with open(os.path.join(workdir, "garbage.nii"), "wb") as f:
        f.write(b"not an image at all" * 30)
    save("four_d.nii", np.ones((3, 3, 3, 2), dtype=np.uint8))
    save("fractional.nii", good.astype(np.float32) * 1.5)
    save("scaled.nii", good.astype(np.int16), slope=2.0)
    save("negative.nii", -good.astype(np.int16))
    save("large.nii", good.astype(np.int32) * 70000)
    with h5py.File(os.path.join(workdir, "no_labels.h5"), "w") as f:
        f.create_dataset("mask", data=good)
    with h5py.File(os.path.join(workdir, "float_labels.h5"), "w") as f:
        f.create_dataset("labels", data=good.astype(float))
    both = ["-material_label_1_E", "2e4", "-material_label_2_E", "4e4"]
    w = lambda name: os.path.join(workdir, name)  # noqa: E731
    cases_bad = [
        ("missing file", ["-lattice_labels", w("none.nii.gz")] + both, "cannot read the label file"),
        ("truncated gzip", ["-lattice_labels", w("truncated.nii.gz")] + both, "truncated or corrupted"),
        ("not NIfTI", ["-lattice_labels", w("garbage.nii")] + both, "not a NIfTI"),
        ("4-D image", ["-lattice_labels", w("four_d.nii")] + both, "one 3-D volume"),
        ("fractional labels", ["-lattice_labels", w("fractional.nii")] + both, "whole numbers"),
        ("scaled values", ["-lattice_labels", w("scaled.nii")] + both, "unscaled"),
        ("negative label", ["-lattice_labels", w("negative.nii")] + both, "0 (no cell) to 65535"),
        ("label above 65535", ["-lattice_labels", w("large.nii")] + both, "0 (no cell) to 65535"),
        ("HDF5 without labels", ["-lattice_labels", w("no_labels.h5")] + both, "no dataset 'labels'"),
        ("HDF5 float labels", ["-lattice_labels", w("float_labels.h5")] + both, "uint8 or uint16"),
        ("label without material", ["-lattice_labels", good_path, "-material_label_1_E", "2e4"],
         "label 2 is in the lattice"),
        ("bad label number", ["-lattice_labels", good_path, "-material_label_x_E", "2e4"], "whole number from 1"),
        ("bad label nu", ["-lattice_labels", good_path] + both + ["-material_label_2_nu", "0.6"], "label 2"),
        ("mask and labels", ["-lattice_labels", good_path, "-lattice_mask", w("no_labels.h5")] + both, "both given"),
    ]
    for name, options, expected in cases_bad:
        directory = os.path.join(workdir, "bad")
        result, _ = cases.launch(mss, ["-problem", "static", "-bc_z0", "fixed"] + options, directory)
        lines = [line for line in result.stderr.strip().splitlines() if line.strip()]
        check(result.returncode == 2 and len(lines) == 1 and expected in lines[0],
              "%s: exit %d, one line: %s" % (name, result.returncode, lines[-1][:150] if lines else ""))
    directory = os.path.join(workdir, "warning")
    result, _ = cases.launch(mss, ["-problem", "static", "-bc_z0", "fixed", "-lattice_labels", good_path] + both
                             + ["-material_label_9_E", "1e5"], directory)
    check(result.returncode == 0 and "material_label_9_* is given but no cell" in result.stderr,
          "material of an absent label: a warning, the run goes on (%s)" % result.stderr.strip()[-100:])


def anatomy(mpiexec, mss, workdir):
    image = os.path.join(workdir, "anatomy_labels.nii.gz")
    made = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "runs", "labels", "anatomy_labels.py"), image],
                          capture_output=True, text=True)
    check(made.returncode == 0, "runs/labels/anatomy_labels.py: %s" % (made.stdout.strip() or made.stderr[-200:]))
    directory = os.path.join(workdir, "anatomy")
    run(mpiexec, mss, 2, os.path.join(ROOT, "runs", "labels", "anatomy.yaml"), directory,
        ["-lattice_labels", image, "-ts_max_time", "0.02", "-output_interval", "0.01"])
    summary = summary_of(directory)
    cells = {k: v["cells"] for k, v in summary["labels"].items()}
    check(summary["status"] == "ok" and cells == {"1": 16323, "2": 11442} and summary["label_image"]["axes"] == "-i+j+k",
          "anatomy at 2 ranks: %s, cells per label %s, axes %s, %s" % (
              summary["status"], cells, summary["label_image"]["axes"], summary["integrator"]))
    # much softer tissue (springs stretched by up to 130 %) runs with the default integrator too
    directory = os.path.join(workdir, "anatomy-soft")
    run(mpiexec, mss, 2, os.path.join(ROOT, "runs", "labels", "anatomy.yaml"), directory,
        ["-lattice_labels", image, "-material_label_1_E", "1.5e3", "-material_label_2_E", "4e3",
         "-ts_max_time", "0.08"], check=False)
    summary = summary_of(directory)
    check(summary["status"] == "ok" and summary["minimum_volume_ratio"] > 0.8,
          "soft anatomy (E 1.5 and 4 kPa) to 0.08 s under %s: %s, minimum V/V0 %.3f" % (
              summary["integrator"], summary["status"][:60], summary["minimum_volume_ratio"]))


def main():
    mpiexec, mss, workdir = sys.argv[1:4]
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    validation(mss, workdir)
    parallel(mpiexec, mss, workdir)
    outputs(mpiexec, mss, workdir)
    nifti(mss, workdir)
    bad_input(mss, workdir)
    anatomy(mpiexec, mss, workdir)
    print("%d failure(s)" % failures)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
