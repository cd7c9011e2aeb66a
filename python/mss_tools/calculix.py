"""CalculiX reference solutions for box scenes: input writer, runner, result reader, field sampler.

The body is the box [0, Lx] x [0, Ly] x [0, Lz] that an mss lattice of the same size covers. It is
meshed with a structured grid of quadratic 20-node hexahedra with reduced integration (C3D20R),
linear elastic material (E, nu, rho) and geometric nonlinearity on (*STEP, NLGEOM), so that large
rotations and finite strains are treated as the mss lattice treats them. Boundary conditions per
face follow mss's names: fixed (u = 0), plate (u prescribed on the whole face), roller (normal u
prescribed); gravity is a *DLOAD GRAV. CalculiX's .dat file gives nodal displacements and the total
reaction force on every constrained face; FemField samples the quadratic displacement field at any
reference point and integrates the deformed volume.

Used by compare.py, work_precision.py, paper_figures.py and tests/validation_check.py (through the
stored references in tests/data). Needs /usr/bin/ccx (Debian calculix-ccx).
"""
import os
import re
import shutil
import subprocess
import time

import numpy as np

FACES = {"x0": (0, 0), "x1": (0, 1), "y0": (1, 0), "y1": (1, 1), "z0": (2, 0), "z1": (2, 1)}

# C3D20R node order in the reference cube [-1, 1]^3 (CalculiX / Abaqus convention).
ELEMENT_NODES = np.array([
    (-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1),
    (0, -1, -1), (1, 0, -1), (0, 1, -1), (-1, 0, -1), (0, -1, 1), (1, 0, 1), (0, 1, 1), (-1, 0, 1),
    (-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)])


def shape_functions(xi):
    """Serendipity shape functions of the 20-node hexahedron and their derivatives.

    xi: (m, 3) reference coordinates. Returns N (m, 20) and dN (m, 20, 3)."""
    xi = np.atleast_2d(xi)
    m = xi.shape[0]
    N = np.empty((m, 20))
    dN = np.empty((m, 20, 3))
    for a, node in enumerate(ELEMENT_NODES):
        p = xi * node  # (m, 3)
        if np.all(node != 0):
            factors = 1 + p
            s = p.sum(axis=1) - 2
            N[:, a] = 0.125 * factors.prod(axis=1) * s
            for d in range(3):
                others = np.prod(np.delete(factors, d, axis=1), axis=1)
                dN[:, a, d] = 0.125 * node[d] * others * (s + factors[:, d])
        else:
            zero = int(np.flatnonzero(node == 0)[0])
            rest = [d for d in range(3) if d != zero]
            bubble = 1 - xi[:, zero] ** 2
            linear = (1 + p[:, rest[0]]) * (1 + p[:, rest[1]])
            N[:, a] = 0.25 * bubble * linear
            dN[:, a, zero] = 0.25 * (-2 * xi[:, zero]) * linear
            dN[:, a, rest[0]] = 0.25 * bubble * node[rest[0]] * (1 + p[:, rest[1]])
            dN[:, a, rest[1]] = 0.25 * bubble * node[rest[1]] * (1 + p[:, rest[0]])
    return N, dN


class Case:
    """A box scene: size, material, per-face conditions, gravity.

    faces: {face: ("fixed" | "plate" | "roller", (ux, uy, uz))}; faces not named are free.
    material: "neo-hooke" (compressible neo-Hookean with the same initial shear and bulk moduli:
    C10 = mu / 2, D1 = 2 / K; it keeps J = det F near 1 as nu -> 1/2, as the hybrid MSS's volume
    correction does) or "linear" (*ELASTIC, which under NLGEOM is St. Venant-Kirchhoff: it keeps
    the trace of the Green strain, not the volume, so it loses 1.5 % of the volume under 10 %
    compression even at nu = 0.4999)."""

    def __init__(self, name, size, E, nu, density=1000.0, faces=None, gravity=(0.0, 0.0, 0.0),
                 material="neo-hooke", element_label=None, label_materials=None):
        """element_label: None (one material), or a function of the element centres (m, 3) that
        returns each element's label, with label_materials {label: (E, nu, density)}."""
        self.element_label = element_label
        self.label_materials = dict(label_materials or {})
        self.name = name
        self.material = material
        self.size = np.asarray(size, dtype=float)
        self.E = float(E)
        self.nu = float(nu)
        self.density = float(density)
        self.faces = dict(faces or {})
        self.gravity = np.asarray(gravity, dtype=float)


class Mesh:
    """Structured C3D20R mesh of the box with m = (mx, my, mz) elements."""

    def __init__(self, size, elements):
        self.size = np.asarray(size, dtype=float)
        self.elements = np.asarray(elements, dtype=int)
        grid = 2 * self.elements + 1  # points of the doubled grid
        index = np.indices(grid).reshape(3, -1).T  # (i, j, k) on the doubled grid
        keep = (index % 2).sum(axis=1) <= 1  # corners and mid-edges; no face or body centres
        self.grid_index = index[keep]
        self.node_number = -np.ones(grid, dtype=np.int64)
        self.node_number[tuple(self.grid_index.T)] = np.arange(1, len(self.grid_index) + 1)
        self.coordinates = self.grid_index * (self.size / (2 * self.elements))
        cells = np.indices(self.elements).reshape(3, -1).T
        self.connectivity = np.empty((len(cells), 20), dtype=np.int64)
        for a, node in enumerate(ELEMENT_NODES):
            points = 2 * cells + 1 + node
            self.connectivity[:, a] = self.node_number[tuple(points.T)]
        self.cell_index = cells

    def face_nodes(self, face):
        axis, side = FACES[face]
        target = 0 if side == 0 else 2 * self.elements[axis]
        return np.flatnonzero(self.grid_index[:, axis] == target) + 1


def write_input(path, case, elements, increments=10):
    """Writes CalculiX's input deck for the case on an elements = (mx, my, mz) mesh."""
    mesh = Mesh(case.size, elements)
    lines = ["** mss validation reference: %s, %s C3D20R elements" % (case.name, "x".join(map(str, elements))),
             "*HEADING", case.name, "*NODE, NSET=NALL"]
    lines += ["%d, %.12g, %.12g, %.12g" % (n + 1, *x) for n, x in enumerate(mesh.coordinates)]
    lines.append("*ELEMENT, TYPE=C3D20R, ELSET=EALL")
    for e, nodes in enumerate(mesh.connectivity):
        lines.append("%d, " % (e + 1) + ", ".join(map(str, nodes[:15])) + ",")
        lines.append(", ".join(map(str, nodes[15:])))
    for face in FACES:
        nodes = mesh.face_nodes(face)
        lines.append("*NSET, NSET=N%s" % face.upper())
        lines += [", ".join(map(str, nodes[i:i + 16])) for i in range(0, len(nodes), 16)]
    if case.element_label is None:
        sections = {"EALL": (case.E, case.nu, case.density)}
    else:
        centres = mesh.coordinates[mesh.connectivity[:, :8] - 1].mean(axis=1)
        labels = np.asarray(case.element_label(centres))
        sections = {}
        for label in np.unique(labels):
            name = "ELABEL%d" % label
            elements = np.flatnonzero(labels == label) + 1
            lines.append("*ELSET, ELSET=%s" % name)
            lines += [", ".join(map(str, elements[i:i + 16])) for i in range(0, len(elements), 16)]
            sections[name] = case.label_materials[int(label)]
    for n, (elset, (E, nu, density)) in enumerate(sections.items()):
        lines += ["*MATERIAL, NAME=SOLID%d" % n]
        if case.material == "linear":
            lines += ["*ELASTIC", "%.12g, %.12g" % (E, nu)]
        elif case.material == "neo-hooke":
            mu = E / (2 * (1 + nu))
            bulk = E / (3 * (1 - 2 * nu))
            lines += ["*HYPERELASTIC, NEO HOOKE", "%.12g, %.12g" % (mu / 2, 2 / bulk)]
        else:
            raise ValueError("unknown FEM material %r: use neo-hooke or linear" % case.material)
        lines += ["*DENSITY", "%.12g" % density, "*SOLID SECTION, ELSET=%s, MATERIAL=SOLID%d" % (elset, n)]
    lines += ["*STEP, NLGEOM, INC=1000", "*STATIC", "%.6g, 1.0, 1e-8, %.6g" % (1.0 / increments, 1.0 / increments),
              "*BOUNDARY"]
    for face, (condition, displacement) in case.faces.items():
        name = "N%s" % face.upper()
        axis = FACES[face][0]
        components = [axis] if condition == "roller" else [0, 1, 2]
        for c in components:
            value = 0.0 if condition == "fixed" else float(displacement[c])
            lines.append("%s, %d, %d, %.12g" % (name, c + 1, c + 1, value))
    g = np.linalg.norm(case.gravity)
    if g > 0:
        direction = case.gravity / g
        lines += ["*DLOAD", "EALL, GRAV, %.12g, %.12g, %.12g, %.12g" % (g, *direction)]
    lines += ["*NODE PRINT, NSET=NALL", "U"]
    for face in case.faces:
        lines += ["*NODE PRINT, NSET=N%s, TOTALS=ONLY" % face.upper(), "RF"]
    lines += ["*END STEP", ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))
    return mesh


NUMBER = r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?"


def read_dat(path, nodes):
    """Last increment's displacements (nodes, 3) and total reaction per node set from a .dat file."""
    with open(path) as f:
        text = f.read()
    blocks = re.split(r"\n\s*(displacements|total force)\s*\([^)]*\)\s*for set\s+(\S+)\s+and time\s+(" + NUMBER +
                      r")\s*\n", text)
    displacement = None
    reactions = {}
    for i in range(1, len(blocks), 4):  # split gives text, then (kind, set, time, body) per block
        kind, node_set, t, body = blocks[i], blocks[i + 1], float(blocks[i + 2]), blocks[i + 3]
        if kind == "displacements":
            values = np.array([list(map(float, line.split())) for line in body.strip().splitlines()
                               if len(line.split()) == 4])
            u = np.zeros((nodes, 3))
            u[values[:, 0].astype(int) - 1] = values[:, 1:]
            displacement = (t, u)
        else:
            reactions[node_set.upper()] = (t, np.array(list(map(float, body.split()[:3]))))
    if displacement is None:
        raise RuntimeError("%s: no displacements found (did CalculiX converge?)" % path)
    if abs(displacement[0] - 1.0) > 1e-9:
        raise RuntimeError("%s: CalculiX stopped at load fraction %g, not 1" % (path, displacement[0]))
    return displacement[1], {name[1:].lower(): value for name, (t, value) in reactions.items()}


def run(case, elements, directory, increments=10, threads=None):
    """Writes, runs and reads back a CalculiX solution. Returns a FemField (with .wall_seconds)."""
    os.makedirs(directory, exist_ok=True)
    job = os.path.join(directory, "job")
    mesh = write_input(job + ".inp", case, elements, increments)
    environment = dict(os.environ)
    if threads:
        environment["OMP_NUM_THREADS"] = str(threads)
        environment["CCX_NPROC_EQUATION_SOLVER"] = str(threads)
    ccx = shutil.which("ccx")
    if ccx is None:
        raise RuntimeError("ccx not found: install the Debian package calculix-ccx")
    start = time.perf_counter()
    result = subprocess.run([ccx, "-i", "job"], cwd=directory, capture_output=True, text=True,
                            env=environment)
    wall = time.perf_counter() - start
    if result.returncode != 0 or "*ERROR" in result.stdout:
        errors = [line for line in result.stdout.splitlines() if "ERROR" in line]
        raise RuntimeError("CalculiX failed in %s: %s" % (directory, "; ".join(errors[-3:]) or result.stderr[-500:]))
    displacement, reactions = read_dat(job + ".dat", len(mesh.coordinates))
    field = FemField(mesh, displacement, reactions)
    field.wall_seconds = wall
    return field


class FemField:
    """The quadratic displacement field of a CalculiX solution on a structured mesh."""

    def __init__(self, mesh, displacement, reactions):
        self.mesh = mesh
        self.displacement = displacement
        self.reactions = reactions
        self.wall_seconds = 0.0

    def _locate(self, points):
        h = self.mesh.size / self.mesh.elements
        cell = np.clip(np.floor(points / h).astype(int), 0, self.mesh.elements - 1)
        xi = 2 * (points - cell * h) / h - 1
        flat = np.ravel_multi_index(tuple(cell.T), tuple(self.mesh.elements))
        return flat, xi

    def sample(self, points):
        """Displacement at reference points (n, 3) inside the box."""
        points = np.asarray(points, dtype=float)
        flat, xi = self._locate(points)
        N, _ = shape_functions(xi)
        nodes = self.mesh.connectivity[flat] - 1  # (n, 20)
        return np.einsum("na,nac->nc", N, self.displacement[nodes])

    def volume(self, order=4):
        """Deformed volume: the integral of det(I + grad u) over the reference box (Gauss order^3)."""
        g, w = np.polynomial.legendre.leggauss(order)
        xi = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
        weight = np.einsum("i,j,k->ijk", w, w, w).ravel()
        _, dN = shape_functions(xi)  # (q, 20, 3)
        h = self.mesh.size / self.mesh.elements
        dN_dX = dN * (2.0 / h)  # affine elements
        u = self.displacement[self.mesh.connectivity - 1]  # (e, 20, 3)
        F = np.eye(3) + np.einsum("eac,qad->eqcd", u, dN_dX)
        return float(np.einsum("eq,q->", np.linalg.det(F), weight) * np.prod(h / 2))


def reference_positions(cells, spacing, particle_id):
    """Reference positions of mss particles from their natural ids (origin at the box corner)."""
    nx, ny, _ = (np.asarray(cells) + 1)
    particle_id = np.asarray(particle_id, dtype=np.int64)
    i = particle_id % nx
    j = (particle_id // nx) % ny
    k = particle_id // (nx * ny)
    return np.stack([i, j, k], axis=1) * float(spacing)
