#!/usr/bin/python3
"""Validation of mss against CalculiX on the cases of python/mss_tools/cases.py.

For every case: CalculiX (C3D20R, NLGEOM) at FEM resolutions --fem (the finest is the reference,
the others show FEM's own convergence), and mss at lattice resolutions --lattice for the hybrid model,
the paper's printed calibration and the classical MSS. Writes a CSV (one row per solution) and
prints a Markdown table of relative errors (see cases.metrics for their definitions).

    /usr/bin/python3 runs/validation/compare.py build/mss --out output/validation [--cases compression_1%_nu0.4999,...]
        [--lattice 1,2,4] [--fem 1,2,3] [--threads 2]
"""
import csv
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from mss_tools import calculix  # noqa: E402
from mss_tools import cases  # noqa: E402

FIELDS = ["case", "model", "solver", "resolution", "unknowns", "wall_seconds", "reaction_error",
          "face_displacement_error", "field_l2_error", "volume_error", "reaction", "face_displacement", "volume"]


def main():
    parser = cases.study_parser(__doc__, "output/validation")
    parser.add_argument("--cases", default="", help="comma-separated case names; default: all")
    parser.add_argument("--lattice", default="1,2,4", help="lattice resolutions (multiples of the base cells)")
    parser.add_argument("--fem", default="1,2,3", help="FEM resolutions; the last is the reference")
    parser.add_argument("--models", default=",".join(cases.MODELS))
    parser.add_argument("--threads", type=int, default=2, help="CalculiX threads")
    arguments = parser.parse_args()
    selected = [c for c in cases.all_cases() if not arguments.cases or c.name in arguments.cases.split(",")]
    if not selected:
        sys.exit("compare.py: no case named %s; known: %s" % (arguments.cases,
                                                                 ", ".join(c.name for c in cases.all_cases())))
    os.makedirs(arguments.out, exist_ok=True)
    rows = []
    for case in selected:
        fem = {}
        for r in map(int, arguments.fem.split(",")):
            fem[r] = calculix.run(case, case.fem_elements(r), os.path.join(arguments.out, "ccx", case.name, str(r)),
                                  increments=case.load_steps, threads=arguments.threads)
        levels = sorted(fem)
        reference = fem[levels[-1]]
        for r in levels:
            errors = cases.fem_difference(case, fem[r], reference) if r != levels[-1] else {}
            rows.append(dict(case=case.name, model="fem", solver="calculix C3D20R", resolution=r,
                             unknowns=3 * len(fem[r].mesh.coordinates), wall_seconds=fem[r].wall_seconds,
                             reaction=fem[r].reactions[case.reaction[0]][case.reaction[1]] if case.reaction else "",
                             volume=fem[r].volume(), **errors))
        for model in arguments.models.split(","):
            for r in map(int, arguments.lattice.split(",")):
                directory = os.path.join(arguments.out, "mss", case.name, model, str(r))
                result = cases.run_mss(arguments.mss, case, r, directory, model)
                m = cases.metrics(case, result, reference)
                rows.append(dict(case=case.name, model=model, solver="mss", resolution=r,
                                 unknowns=3 * result.summary["particles"], wall_seconds=result.wall_seconds,
                                 reaction_error=m.get("reaction_error", ""),
                                 face_displacement_error=m["face_displacement_error"],
                                 field_l2_error=m["field_l2_error"], volume_error=m["volume_error"],
                                 reaction=m.get("reaction_mss", ""), face_displacement=m["face_displacement_mss"],
                                 volume=m["volume_mss"]))
        print("finished %s" % case.name, file=sys.stderr, flush=True)
    path = os.path.join(arguments.out, "validation.csv")
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    print("| case | model | resolution | unknowns | wall (s) | reaction | mean face u | field L2 | volume/V0 |")
    print("|---|---|---|---|---|---|---|---|---|")
    number = lambda v: "%.2e" % v if v != "" else "-"
    for row in rows:
        print("| %s | %s | %d | %d | %.2f | %s | %s | %s | %s |" % (
            row["case"], row["model"], row["resolution"], row["unknowns"], row["wall_seconds"],
            number(row.get("reaction_error", "")), number(row.get("face_displacement_error", "")),
            number(row.get("field_l2_error", "")), number(row.get("volume_error", ""))))
    print("wrote %s" % path, file=sys.stderr)


if __name__ == "__main__":
    main()
