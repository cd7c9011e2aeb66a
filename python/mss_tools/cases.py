"""The validation cases, as CalculiX cases and as mss options, and the comparison metrics.

Every case is a box of size L that an mss lattice of n cells per unit of resolution covers; the same
Case object drives the CalculiX input (calculix.py) and the mss command line (mss_options), so the
two solve the same geometry, material and boundary conditions.
"""
import argparse
import json
import os
import shlex
import subprocess
import time

import h5py
import numpy as np

from mss_tools import calculix

# Models compared on every case: the hybrid MSS with MODEL.md's corrections (mss's default), the
# hybrid MSS with the paper's printed calibration, and the classical MSS (springs only).
MODELS = {
    "hybrid": [],
    "paper": ["-material_calibration", "paper"],
    "classical": ["-material_volume_correction", "false"],
}


class ValidationCase(calculix.Case):
    """A calculix.Case with its mss lattice shape and the quantities compared.

    base_cells: lattice cells at resolution 1 (resolution r uses r * base_cells cells);
    fem_base: FEM elements at resolution 1 (default base_cells; at least 2 through a bent thickness,
    since one reduced-integration C3D20R through it has hourglass modes).
    reaction: (face, component) of the reaction force compared; None for none.
    face_displacement: (face, component) of the mean face displacement compared."""

    def __init__(self, name, size, base_cells, E, nu, faces, gravity=(0, 0, 0), reaction=None,
                 face_displacement=None, load_steps=5, density=1000.0, fem_base=None):
        super().__init__(name, size, E, nu, density, faces, gravity)
        self.base_cells = np.asarray(base_cells, dtype=int)
        self.fem_base = np.asarray(fem_base if fem_base is not None else base_cells, dtype=int)
        self.reaction = reaction
        self.face_displacement = face_displacement
        self.load_steps = load_steps

    def cells(self, resolution):
        return self.base_cells * resolution

    def spacing(self, resolution):
        return float(self.size[0] / self.cells(resolution)[0])

    def fem_elements(self, resolution):
        return tuple(int(c) for c in self.fem_base * resolution)


def compression(strain, nu, E=20e3):
    """Bonded compression of the paper's 5 x 5 x 5 block: z0 fixed, the z1 plate moved down."""
    return ValidationCase("compression_%g%%_nu%g" % (100 * strain, nu), (5, 5, 5), (5, 5, 5), E, nu,
                          {"z0": ("fixed", (0, 0, 0)), "z1": ("plate", (0, 0, -5 * strain))},
                          reaction=("z1", 2), face_displacement=("x1", 0), load_steps=max(2, int(round(100 * strain))))


def beam(nu, E=400e3):
    """The paper's cantilever: 10 x 2 x 2 cm, clamped at x0, under gravity."""
    return ValidationCase("beam_nu%g" % nu, (0.1, 0.02, 0.02), (10, 2, 2), E, nu, {"x0": ("fixed", (0, 0, 0))},
                          gravity=(0, 0, -9.81), reaction=None, face_displacement=("x1", 2), load_steps=5,
                          fem_base=(10, 2, 2))


def shear(nu=0.49, E=20e3):
    """Simple shear between bonded plates: 2 x 2 x 1 cm, the z1 plate moved 5 % of the height along x."""
    return ValidationCase("shear_nu%g" % nu, (0.02, 0.02, 0.01), (4, 4, 2), E, nu,
                          {"z0": ("fixed", (0, 0, 0)), "z1": ("plate", (5e-4, 0, 0))}, reaction=("z1", 0),
                          face_displacement=("x1", 0), load_steps=4)


def all_cases():
    cases = [compression(s, nu) for s in (0.01, 0.1) for nu in (0.3, 0.45, 0.49, 0.4999)]
    return cases + [beam(0.3), beam(0.45), shear()]


def mss_options(case, resolution, model="hybrid"):
    """mss's command-line options for the case (static problem)."""
    options = ["-problem", "static", "-lattice_cells", ",".join(map(str, case.cells(resolution))),
               "-lattice_spacing", repr(case.spacing(resolution)), "-material_E", repr(case.E), "-material_nu",
               repr(case.nu), "-material_density", repr(case.density), "-load_steps", str(case.load_steps)]
    if np.any(case.gravity):
        options += ["-gravity", ",".join(map(repr, case.gravity))]
    for face, (condition, displacement) in case.faces.items():
        options += ["-bc_" + face, condition]
        if condition != "fixed":
            options += ["-bc_%s_displacement" % face, ",".join(map(repr, displacement))]
    return options + MODELS[model]


class MssResult:
    """What one mss run gives back: summary.json, reference and deformed particle positions."""

    def __init__(self, directory, case, resolution, wall_seconds):
        with open(os.path.join(directory, "summary.json")) as f:
            self.summary = json.load(f)
        with h5py.File(os.path.join(directory, "final.h5"), "r") as f:
            ids = f["particle_id"][:]
            self.position = f["position"][:]
        self.reference = calculix.reference_positions(case.cells(resolution), case.spacing(resolution), ids)
        self.displacement = self.position - self.reference
        self.wall_seconds = wall_seconds


def study_parser(description, default_out):
    """The command line every study script shares: the mss program and the output folder (--out)."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mss")
    parser.add_argument("--out", default=default_out)
    return parser


def launch(mss, options, directory, ranks=1, mpiexec="", timeout=None):
    """Runs `mss run OPTIONS` into directory (replacing earlier results there), on `ranks` ranks
    through mpiexec when given. Returns the completed process and its wall time (s)."""
    launcher = shlex.split(mpiexec) + ["-n", str(ranks)] if mpiexec else []
    command = launcher + [mss, "run"] + list(options) + ["-output_dir", directory, "-output_overwrite", "true",
                                                         "-progress_interval", "0"]
    start = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    return result, time.perf_counter() - start


def run_mss(mss, case, resolution, directory, model="hybrid", extra=(), ranks=1, mpiexec=""):
    """Runs mss on the case; returns an MssResult, or raises with mss's own message."""
    result, wall = launch(mss, mss_options(case, resolution, model) + list(extra), directory, ranks, mpiexec)
    if result.returncode != 0:
        raise RuntimeError("mss failed (%s): %s" % (" ".join(result.args), result.stderr.strip()[-400:]))
    return MssResult(directory, case, resolution, wall)


def face_mask(case, reference, face):
    axis, side = calculix.FACES[face]
    target = 0.0 if side == 0 else case.size[axis]
    return np.abs(reference[:, axis] - target) < 1e-9 * case.size.max()


def metrics(case, mss, fem):
    """Relative errors of an mss result against a FEM field (all sampled at the mss particles).

    reaction: |R_mss - R_fem| / |R_fem| on the case's loaded face and component;
    face_displacement: |mean u_mss - mean u_fem| / |mean u_fem| over the particles of the face;
    field_l2: sqrt(sum |u_mss - u_fem|^2 / sum |u_fem|^2) over all particles;
    volume: |V_mss - V_fem| / V0 (V0 the undeformed volume)."""
    u_fem = fem.sample(mss.reference)
    result = {}
    if case.reaction:
        face, component = case.reaction
        r_mss = mss.summary["faces"][face]["reaction"][component]
        r_fem = fem.reactions[face][component]
        result.update(reaction_mss=r_mss, reaction_fem=r_fem, reaction_error=abs(r_mss - r_fem) / abs(r_fem))
    face, component = case.face_displacement
    mask = face_mask(case, mss.reference, face)
    d_mss = float(mss.displacement[mask, component].mean())
    d_fem = float(u_fem[mask, component].mean())
    result.update(face_displacement_mss=d_mss, face_displacement_fem=d_fem,
                  face_displacement_error=abs(d_mss - d_fem) / abs(d_fem))
    result["field_l2_error"] = float(np.sqrt(((mss.displacement - u_fem) ** 2).sum() / (u_fem ** 2).sum()))
    v0 = float(np.prod(case.size))
    v_mss = mss.summary["volume_final"]
    v_fem = fem.volume()
    result.update(volume_mss=v_mss, volume_fem=v_fem, volume_error=abs(v_mss - v_fem) / v0)
    return result


def fem_difference(case, coarse, fine):
    """The same metrics between two FEM solutions, sampled at the coarse mesh's nodes: FEM's own
    convergence."""
    points = coarse.mesh.coordinates
    u_c, u_f = coarse.displacement, fine.sample(points)
    result = {}
    if case.reaction:
        face, component = case.reaction
        result["reaction_error"] = abs(coarse.reactions[face][component] - fine.reactions[face][component]) / abs(
            fine.reactions[face][component])
    face, component = case.face_displacement
    mask = face_mask(case, points, face)
    result["face_displacement_error"] = abs(u_c[mask, component].mean() - u_f[mask, component].mean()) / abs(
        u_f[mask, component].mean())
    result["field_l2_error"] = float(np.sqrt(((u_c - u_f) ** 2).sum() / (u_f ** 2).sum()))
    result["volume_error"] = abs(coarse.volume() - fine.volume()) / float(np.prod(case.size))
    return result


class StoredField:
    """A FEM reference stored by store_reference.py: the displacement at the particles of one
    lattice, reactions and volume; stands in for a calculix.FemField in metrics()."""

    def __init__(self, path):
        with open(path) as f:
            record = json.load(f)
        self.record = record
        self.cells = np.asarray(record["lattice_cells"])
        self.spacing = float(record["lattice_spacing"])
        self.displacement = np.asarray(record["displacement"], dtype=float)
        self.reactions = {face: np.asarray(value) for face, value in record["reactions"].items()}
        self._volume = float(record["volume"])

    def sample(self, points):
        index = np.rint(np.asarray(points) / self.spacing).astype(np.int64)
        if np.abs(index * self.spacing - points).max() > 1e-9 * self.spacing * self.cells.max():
            raise ValueError("points are not particles of the stored lattice")
        nx, ny = self.cells[0] + 1, self.cells[1] + 1
        return self.displacement[index[:, 0] + nx * (index[:, 1] + ny * index[:, 2])]

    def volume(self):
        return self._volume
