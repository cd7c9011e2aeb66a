#!/usr/bin/python3
"""Stores CalculiX reference results for the CTest validation set (tests/validation_check.py).

For each case of REFERENCES: solves it with CalculiX at the given FEM resolution and stores, in
tests/data/<case>.json, the reaction forces, the deformed volume and the FEM displacement sampled at
the particles of the lattice the test runs (natural particle order), with the FEM metadata.

    /usr/bin/python3 runs/validation/store_reference.py [--out tests/data] [--work /tmp/mss-references]
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from mss_tools import calculix  # noqa: E402
from mss_tools import cases  # noqa: E402

# (case, lattice resolution of the test, FEM resolution of the reference)
REFERENCES = [(cases.compression(0.01, 0.4999), 2, 3), (cases.beam(0.3), 4, 3)]


def lattice_points(case, resolution):
    cells = case.cells(resolution)
    ids = np.arange(np.prod(cells + 1))
    return calculix.reference_positions(cells, case.spacing(resolution), ids)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data"))
    parser.add_argument("--work", default="/tmp/mss-references")
    parser.add_argument("--threads", type=int, default=2)
    arguments = parser.parse_args()
    os.makedirs(arguments.out, exist_ok=True)
    version = subprocess.run(["ccx", "-v"], capture_output=True, text=True).stdout.strip()
    for case, lattice_resolution, fem_resolution in REFERENCES:
        fem = calculix.run(case, case.fem_elements(fem_resolution), os.path.join(arguments.work, case.name),
                           increments=case.load_steps, threads=arguments.threads)
        points = lattice_points(case, lattice_resolution)
        record = {
            "case": case.name,
            "made_by": "runs/validation/store_reference.py",
            "date": datetime.date.today().isoformat(),
            "machine": platform.node(),
            "calculix": version,
            "fem": {"element": "C3D20R", "nlgeom": True, "material": case.material,
                    "elements": list(case.fem_elements(fem_resolution)), "increments": case.load_steps,
                    "wall_seconds": fem.wall_seconds},
            "lattice_cells": [int(c) for c in case.cells(lattice_resolution)],
            "lattice_spacing": case.spacing(lattice_resolution),
            "reactions": {face: list(map(float, value)) for face, value in fem.reactions.items()},
            "volume": fem.volume(),
            "displacement": np.round(fem.sample(points), 15).tolist(),
        }
        path = os.path.join(arguments.out, case.name.replace("%", "pct") + ".json")
        with open(path, "w") as f:
            json.dump(record, f, indent=0)
        print("wrote %s (%d particles, CalculiX %.1f s)" % (path, len(points), fem.wall_seconds))


if __name__ == "__main__":
    main()
