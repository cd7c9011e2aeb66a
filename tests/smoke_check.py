#!/usr/bin/python3
"""Runs a scene of runs/ at 2 ranks and checks a physical quantity of its result (CTest smoke.*).

    smoke_check.py MPIEXEC MSS WORKDIR SCENE

Each scene has its own check below, keyed by the scene's name; a scene without one fails, so that
every scene in runs/ states what it must show. The quantities (from summary.json):
  beam         the support carries the weight: x0 reaction z = rho V g (1e-9), the tip sags
  compression  the hybrid model keeps the volume (V/V0 > 0.999) and the plates' reactions balance
  organ        the damped organ has nearly settled: the support carries the weight within 10 %,
               kinetic energy below 1 % of the elastic energy, volume within 1 %
  shear        the plates' reactions balance; the apparent shear modulus within 20 % of E/(2(1+nu))
  tension      uniaxial stress returns E and nu within 1 %
"""
import json
import os
import shlex
import subprocess
import sys

GRAVITY = 9.81


def near(value, expected, tolerance):
    return abs(value - expected) <= tolerance * abs(expected)


def beam(s):
    weight = 1000 * s["volume_initial"] * GRAVITY
    return [("x0 reaction z = weight", near(s["faces"]["x0"]["reaction"][2], weight, 1e-9)),
            ("tip sags", s["faces"]["x1"]["mean_displacement"][2] < 0)]


def compression(s):
    z0, z1 = s["faces"]["z0"]["reaction"][2], s["faces"]["z1"]["reaction"][2]
    return [("V/V0 > 0.999", s["volume_final"] / s["volume_initial"] > 0.999),
            ("plate pushes down", z1 < 0), ("reactions balance", near(-z0, z1, 1e-8))]


def organ(s):
    weight = 1050 * s["volume_initial"] * GRAVITY
    energy = s["energy"]
    return [("z0 reaction z = weight (10 %)", near(s["faces"]["z0"]["reaction"][2], weight, 0.1)),
            ("kinetic < 1 % of elastic", energy["kinetic"] < 0.01 * energy["elastic"]),
            ("volume within 1 %", near(s["volume_final"], s["volume_initial"], 0.01))]


def shear(s):
    z0, z1 = s["faces"]["z0"]["reaction"][0], s["faces"]["z1"]["reaction"][0]
    area, height, displacement = (8 * 0.0025) ** 2, 4 * 0.0025, 5e-4
    modulus = 20e3 / (2 * (1 + 0.49))
    apparent = z1 / area / (displacement / height)
    return [("reactions balance", near(-z0, z1, 1e-8)),
            ("shear modulus within 20 %% (%.0f Pa of %.0f)" % (apparent, modulus), near(apparent, modulus, 0.2))]


def tension(s):
    area, length, width, stretch = 36e-6, 0.01, 0.006, 1e-4
    strain = stretch / length
    young = s["faces"]["z1"]["reaction"][2] / area / strain
    poisson = -s["faces"]["x1"]["mean_displacement"][0] / width / strain
    return [("E within 1 %% (%.0f)" % young, near(young, 50e3, 0.01)),
            ("nu within 1 %% (%.4f)" % poisson, near(poisson, 0.45, 0.01))]


CHECKS = {"beam": beam, "compression": compression, "organ": organ, "shear": shear, "tension": tension}


def main():
    mpiexec, mss, workdir, scene = sys.argv[1:5]
    name = os.path.splitext(os.path.basename(scene))[0]
    if name not in CHECKS:
        sys.exit("FAILED: scene %s has no check in %s" % (name, __file__))
    command = shlex.split(mpiexec) + ["-n", "2", mss, "run", scene, "-output_dir", workdir, "-output_overwrite",
                                      "true", "-progress_interval", "0"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    print(result.stdout)
    if result.returncode != 0:
        sys.exit("FAILED: exit %d\n%s" % (result.returncode, result.stderr))
    with open(os.path.join(workdir, "summary.json")) as f:
        summary = json.load(f)
    results = CHECKS[name](summary)
    for label, ok in results:
        print("%-50s %s" % (label, "ok" if ok else "FAILED"))
    failed = [label for label, ok in results if not ok]
    print("PASSED" if not failed else "FAILED")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
