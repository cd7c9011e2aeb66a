#!/usr/bin/python3
"""Reduced validation set: mss against stored CalculiX results (tests/data, made by
runs/validation/store_reference.py: C3D20R, NLGEOM, neo-Hookean with the same E and nu).

    validation_check.py MSS MPIEXEC RANKS CASE

Cases and tolerances (relative errors as defined in python/mss_tools/cases.py metrics; measured
values on 2026-12-13 are in brackets, the tolerance leaves room for round-off and solver changes,
not for a change of the model):
  compression: bonded 1 % compression at nu = 0.4999, E = 20 kPa, 10^3 cells against FEM 15^3
    reaction on z1 <= 2e-2 [1.18e-2], mean x1 bulge <= 5e-2 [2.94e-2], field L2 <= 3e-2 [1.61e-2],
    volume |V - V_fem| / V0 <= 1e-5 [1.9e-7]; the classical MSS must miss the reaction by > 20 %
    [31 %], so the check can tell the two models apart.
  beam: cantilever under gravity, nu = 0.3, E = 400 kPa, 40x8x8 cells against FEM 30x6x6
    tip deflection (mean z displacement of x1) <= 3.5e-2 [2.11e-2], field L2 <= 3.5e-2 [2.14e-2];
    sanity: tip deflection within 10 % of Timoshenko's small-deflection formula
    q L^4 / (8 E I) + q L^2 / (2 kappa G A), kappa = 5/6 [mss 9.149 mm, CalculiX 9.346 mm,
    formula 9.580 mm].
"""
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "python"))

from mss_tools import cases  # noqa: E402

CHECKS = {
    "compression": (cases.compression(0.01, 0.4999), 2, "compression_1pct_nu0.4999.json",
                    {"reaction_error": 2e-2, "face_displacement_error": 5e-2, "field_l2_error": 3e-2,
                     "volume_error": 1e-5}),
    "beam": (cases.beam(0.3), 4, "beam_nu0.3.json", {"face_displacement_error": 3.5e-2, "field_l2_error": 3.5e-2}),
}


def timoshenko_tip(case):
    length, width, height = case.size
    area = width * height
    inertia = width * height ** 3 / 12
    q = case.density * abs(case.gravity[2]) * area
    shear_modulus = case.E / (2 * (1 + case.nu))
    return q * length ** 4 / (8 * case.E * inertia) + q * length ** 2 / (2 * 5.0 / 6.0 * shear_modulus * area)


def main():
    mss, mpiexec, ranks, name = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    case, resolution, reference_file, tolerances = CHECKS[name]
    reference = cases.StoredField(os.path.join(HERE, "data", reference_file))
    failures = []
    with tempfile.TemporaryDirectory(prefix="mss-validation.") as work:
        result = cases.run_mss(mss, case, resolution, os.path.join(work, "hybrid"), "hybrid", ranks=ranks,
                               mpiexec=mpiexec)
        errors = cases.metrics(case, result, reference)
        for key, tolerance in tolerances.items():
            verdict = "ok" if errors[key] <= tolerance else "FAILED"
            if verdict != "ok":
                failures.append(key)
            print("%-12s %-24s %.3e (tolerance %.1e) %s" % (name, key, errors[key], tolerance, verdict))
        if name == "compression":
            classical = cases.run_mss(mss, case, resolution, os.path.join(work, "classical"), "classical",
                                      ranks=ranks, mpiexec=mpiexec)
            miss = cases.metrics(case, classical, reference)["reaction_error"]
            verdict = "ok" if miss > 0.2 else "FAILED"
            if verdict != "ok":
                failures.append("classical_reaction")
            print("%-12s %-24s %.3e (must exceed 2.0e-01) %s" % (name, "classical reaction_error", miss, verdict))
        if name == "beam":
            tip = -errors["face_displacement_mss"]
            formula = timoshenko_tip(case)
            fem_tip = -errors["face_displacement_fem"]
            verdict = "ok" if abs(tip - formula) <= 0.1 * formula else "FAILED"
            if verdict != "ok":
                failures.append("timoshenko")
            print("%-12s tip deflection mss %.4e m, CalculiX %.4e m, Timoshenko %.4e m %s" % (
                name, tip, fem_tip, formula, verdict))
    print("FAILED: %s" % ", ".join(failures) if failures else "PASSED")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
