#!/usr/bin/python3
"""Heterogeneous tissue against CalculiX: the same voxel geometry and a material per label.

Cases (static, 0.1 % compression: the small-strain regime where both codes model the same linear
material; at 1 % and 5 % the lattice and the neo-Hookean FEM differ by 1.4 % and 7 % in the
reaction of one homogeneous material, a constitutive difference that labels do not change, labels from a voxel map, see cases()):
  layered_same_nu   a column, lower half E = 20 kPa, upper half 60 kPa, both nu = 0.3, in uniaxial
                    compression (rollers on x0, y0, z0; the z1 roller moved down)
  layered_nu        the same column with nu = 0.3 below and 0.45 above
  inclusion         a soft, nearly incompressible block (E = 20 kPa, nu = 0.499) with a stiff sphere
                    (E = 200 kPa, nu = 0.3) at its centre, in bonded compression (z0 fixed, z1 plate)

The voxel map is fixed (the base voxels of each case); mss runs it at resolutions 1 and 2 (each
voxel one or 2^3 cells: lattice_labels with the map upsampled), CalculiX (C3D20R, neo-Hookean,
NLGEOM, one element set per label) at FEM resolutions 1, 2 (and 3 with --fine): each element lies
in one voxel and takes its label. Prints, per case, the mss errors against the finest FEM
solution (reaction on the loaded face, mean x1 face displacement, displacement field L2) and the
FEM's own difference between its resolutions; writes OUT/heterogeneous.json.

    /usr/bin/python3 runs/validation/heterogeneous.py build/mss [--out output/heterogeneous] [--fine]
        [--mss-resolutions 1,2,3] [--reuse] [--store tests/data]
--store also writes the reduced CTest references; --reuse reads the CalculiX results of an earlier
run in --out instead of solving again (the 18^3 inclusion mesh of --fine takes 12 minutes here).
"""
import json
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from mss_tools import calculix  # noqa: E402
from mss_tools import cases  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
STRAIN = 0.001  # compression of every case
# The CTest references (tests/data/labels_CASE.json): the finest FEM at this mss resolution.
TEST_RESOLUTION = 2


class LabelCase(cases.ValidationCase):
    """A box case whose voxels (base_cells, a label map) carry materials {label: (E, nu, rho)}."""

    def __init__(self, name, size, voxels, materials, faces, reaction, face_displacement, load_steps=2):
        super().__init__(name, size, voxels.shape, materials[1][0], materials[1][1], faces, reaction=reaction,
                         face_displacement=face_displacement, load_steps=load_steps)
        self.voxels = voxels
        self.label_materials = dict(materials)
        self.voxel_size = self.size / np.asarray(voxels.shape)
        self.element_label = self.label_at

    def label_at(self, points):
        index = np.floor(np.asarray(points) / self.voxel_size).astype(int)
        index = np.minimum(np.maximum(index, 0), np.asarray(self.voxels.shape) - 1)
        return self.voxels[index[:, 0], index[:, 1], index[:, 2]]

    def label_map(self, resolution):
        """The voxel map upsampled to the lattice of a resolution (each voxel r^3 cells)."""
        r = resolution
        return np.repeat(np.repeat(np.repeat(self.voxels, r, axis=0), r, axis=1), r, axis=2)

    def mss_options(self, resolution, directory):
        path = os.path.join(directory, "labels.h5")
        os.makedirs(directory, exist_ok=True)
        with h5py.File(path, "w") as f:
            f.create_dataset("labels", data=self.label_map(resolution).astype(np.uint8))
        options = ["-lattice_labels", path]
        for label, (E, nu, density) in sorted(self.label_materials.items()):
            options += ["-material_label_%d_E" % label, repr(E), "-material_label_%d_nu" % label, repr(nu),
                        "-material_label_%d_density" % label, repr(density)]
        return options


def series_reaction(case):
    """Layers in uniaxial stress, small strain: F = A u / sum(L_i / E_i). A lower bound (Reuss):
    layers of different E contract differently across, and the bonded interface stiffens the column."""
    compliance = sum(case.size[2] / 2 / case.label_materials[label][0] for label in (1, 2))
    return -case.size[0] * case.size[1] * STRAIN * case.size[2] / compliance


def layered_column(name, nu_upper):
    voxels = np.ones((2, 2, 4), dtype=np.uint8)
    voxels[:, :, 2:] = 2
    size = (0.01, 0.01, 0.02)
    faces = {"x0": ("roller", (0, 0, 0)), "y0": ("roller", (0, 0, 0)), "z0": ("roller", (0, 0, 0)),
             "z1": ("roller", (0, 0, -STRAIN * size[2]))}
    return LabelCase(name, size, voxels, {1: (20e3, 0.3, 1000.0), 2: (60e3, nu_upper, 1000.0)}, faces,
                     reaction=("z1", 2), face_displacement=("x1", 0))


def inclusion():
    n = 6
    centres = np.arange(n) + 0.5
    x, y, z = np.meshgrid(centres, centres, centres, indexing="ij")
    voxels = np.ones((n, n, n), dtype=np.uint8)
    voxels[(x - n / 2) ** 2 + (y - n / 2) ** 2 + (z - n / 2) ** 2 <= (0.3 * n) ** 2] = 2
    size = (0.03, 0.03, 0.03)
    faces = {"z0": ("fixed", (0, 0, 0)), "z1": ("plate", (0, 0, -STRAIN * size[2]))}
    return LabelCase("inclusion", size, voxels, {1: (20e3, 0.499, 1000.0), 2: (200e3, 0.3, 1000.0)}, faces,
                     reaction=("z1", 2), face_displacement=("x1", 0))


def all_cases():
    return [layered_column("layered_same_nu", 0.3), layered_column("layered_nu", 0.45), inclusion()]


def fem_solution(case, resolution, directory, reuse):
    """CalculiX at a FEM resolution; with reuse, the .dat of an earlier run in directory when there is one."""
    dat = os.path.join(directory, "job.dat")
    if reuse and os.path.exists(dat):
        mesh = calculix.Mesh(case.size, case.fem_elements(resolution))
        displacement, reactions = calculix.read_dat(dat, len(mesh.coordinates))
        field = calculix.FemField(mesh, displacement, reactions)
        field.wall_seconds = float("nan")
        return field
    return calculix.run(case, case.fem_elements(resolution), directory)


def run_case(mss, case, out, fem_resolutions, mss_resolutions, reuse=False):
    fem = {}
    for r in fem_resolutions:
        fem[r] = fem_solution(case, r, os.path.join(out, case.name, "fem_%d" % r), reuse)
        print("  CalculiX %s elements: %.1f s, reaction %.6g N" % (
            "x".join(map(str, case.fem_elements(r))), fem[r].wall_seconds, fem[r].reactions[case.reaction[0]][2]))
    finest = fem[max(fem_resolutions)]
    record = {"fem": {}, "mss": {}}
    for r in fem_resolutions[:-1]:
        record["fem"][r] = cases.fem_difference(case, fem[r], finest)
    for r in mss_resolutions:
        directory = os.path.join(out, case.name, "mss_%d" % r)
        result, wall = cases.launch(mss, cases.mss_options(case, r) + case.mss_options(r, directory), directory)
        if result.returncode != 0:
            raise RuntimeError("mss failed: %s" % result.stderr.strip()[-400:])
        record["mss"][r] = cases.metrics(case, cases.MssResult(directory, case, r, wall), finest)
        record["mss"][r]["wall_seconds"] = wall
    return record, finest


def store_reference(case, finest, resolution, directory):
    """The finest FEM field at the particles of the CTest lattice, as store_reference.py stores."""
    cells = case.cells(resolution)
    spacing = case.spacing(resolution)
    points = calculix.reference_positions(cells, spacing, np.arange(np.prod(cells + 1)))  # natural order
    record = {"case": case.name, "resolution": resolution, "lattice_cells": cells.tolist(), "lattice_spacing": spacing,
              "fem_elements": list(finest.mesh.elements.tolist()),
              "displacement": finest.sample(points).tolist(),
              "reactions": {face: value.tolist() for face, value in finest.reactions.items()},
              "volume": finest.volume()}
    path = os.path.join(directory, "labels_%s.json" % case.name)
    with open(path, "w") as f:
        json.dump(record, f)
    print("  stored %s" % path)


def main():
    parser = cases.study_parser(__doc__, "output/heterogeneous")
    parser.add_argument("--fine", action="store_true", help="FEM resolutions 1, 2, 3 (else 1, 2)")
    parser.add_argument("--store", default="", help="folder for the CTest references (tests/data)")
    parser.add_argument("--mss-resolutions", default="1,2", help="mss resolutions (cells per voxel edge)")
    parser.add_argument("--reuse", action="store_true", help="read CalculiX results of an earlier run in --out")
    args = parser.parse_args()
    fem_resolutions = [1, 2, 3] if args.fine else [1, 2]
    results = {}
    for case in all_cases():
        print("%s: voxels %s, labels %s" % (case.name, "x".join(map(str, case.voxels.shape)),
                                           {int(k): int(v) for k, v in zip(*np.unique(case.voxels, return_counts=True))}))
        mss_resolutions = [int(r) for r in args.mss_resolutions.split(",")]
        record, finest = run_case(args.mss, case, args.out, fem_resolutions, mss_resolutions, args.reuse)
        results[case.name] = record
        if case.name == "layered_same_nu":
            record["series_reaction"] = series_reaction(case)
            print("  uniaxial-stress (Reuss) bound: reaction %.6g N (finest mss: %.6g N, FEM: %.6g N)" % (
                record["series_reaction"], record["mss"][mss_resolutions[-1]]["reaction_mss"],
                record["mss"][mss_resolutions[-1]]["reaction_fem"]))
        for r, m in record["mss"].items():
            print("  mss resolution %d (%s cells, %.2f s): reaction %.3e, x1 displacement %.3e, field L2 %.3e" % (
                r, "x".join(map(str, case.cells(r))), m["wall_seconds"], m["reaction_error"],
                m["face_displacement_error"], m["field_l2_error"]))
        for r, m in record["fem"].items():
            print("  FEM resolution %d vs %d: reaction %.3e, x1 displacement %.3e, field L2 %.3e" % (
                r, max(fem_resolutions), m["reaction_error"], m["face_displacement_error"], m["field_l2_error"]))
        if args.store:
            store_reference(case, finest, TEST_RESOLUTION, args.store)
    with open(os.path.join(args.out, "heterogeneous.json"), "w") as f:
        json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
