#!/usr/bin/python3
"""Numerical stability on stiff and extreme cases: a table of what mss does.

On a 4x4x4-cell block (h = 1 cm, rho = 1000 kg/m^3):
  nu       nu in {0.3, 0.45, 0.49, 0.499, 0.4999, 0.49999} (E = 20 kPa): 10 % bonded compression,
           static; the same ramped over 0.05 s, dynamic with the default integrator and with
           generalized-alpha; free vibration from a 1 % stretch (energy drift).
  E        E from 1 kPa to 10 MPa (nu = 0.45): free vibration, default explicit and alpha2.
  strain   bonded compression up to 50 % (static), hybrid at nu = 0.3 and 0.4999, classical at 0.4999.
  dt       free vibration at nu = 0.45 and 0.4999 with dt = 0.5x .. 100x the estimated explicit limit,
           for velocity Verlet (-force_dt true above the limit), generalized-alpha, BDF2, backward Euler.
  impact   a plate hitting the top face at 1, 10 and 100 m/s until 20 % compression, then held
           (nu = 0.45 and 0.4999), explicit default and alpha2.
For each run: the program's status and exit code, its message on failure, energy drift
|E(t_end) - E(0)| / E(0) (free vibration only, no damping), minimum V/V0 over the run's checks,
steps and rejected steps. Writes <out>/stability.csv and prints a Markdown table.

    /usr/bin/python3 runs/stability_study.py build/mss [--out output/stability]
"""
import csv
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from mss_tools import cases  # noqa: E402

BLOCK = ["-lattice_cells", "4,4,4", "-lattice_spacing", "0.01", "-material_density", "1000"]
FIELDS = ["family", "case", "integrator", "dt_factor", "status", "exit_code", "energy_drift", "minimum_volume_ratio",
          "steps", "rejected_steps", "message"]


def run(mss, directory, options):
    result, _ = cases.launch(mss, BLOCK + options, directory, timeout=600)
    summary = {}
    path = os.path.join(directory, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            summary = json.load(f)
        os.remove(path)
    message = ""
    if result.returncode != 0:
        lines = [line for line in result.stderr.splitlines() if line.startswith("mss:")]
        message = lines[-1][5:] if lines else result.stderr.strip()[-200:]
    return result.returncode, summary, message


def energy(summary):
    e = summary.get("energy", {})
    return e.get("elastic", 0.0) + e.get("kinetic", 0.0) + e.get("gravity", 0.0)


INTEGRATORS = {
    "default": [],
    "verlet": ["-ts_type", "basicsymplectic"],
    "alpha2": ["-ts_type", "alpha2"],
    "bdf2": ["-ts_type", "bdf", "-ts_bdf_order", "2", "-ts_adapt_type", "none"],
    "beuler": ["-ts_type", "beuler"],
    "static": ["-problem", "static"],
}


def main():
    parser = cases.study_parser(__doc__, "output/stability")
    arguments = parser.parse_args()
    os.makedirs(arguments.out, exist_ok=True)
    directory = os.path.join(arguments.out, "run")
    rows = []

    def record(family, case, integrator, options, dt_factor="", initial_energy=None):
        code, summary, message = run(arguments.mss, directory, INTEGRATORS[integrator] + options)
        drift = ""
        if initial_energy and summary.get("status") == "ok":
            drift = abs(energy(summary) - initial_energy) / initial_energy
        rows.append(dict(family=family, case=case, integrator=integrator, dt_factor=dt_factor,
                         status=summary.get("status", "no summary"), exit_code=code, energy_drift=drift,
                         minimum_volume_ratio=summary.get("minimum_volume_ratio", ""),
                         steps=summary.get("steps", ""),
                         rejected_steps=summary.get("solver", {}).get("rejected_steps", ""), message=message))
        print("%-8s %-28s %-8s %-6s %s" % (family, case, integrator, dt_factor, rows[-1]["status"]),
              file=sys.stderr, flush=True)

    def compression(strain, ramp=None):
        options = ["-bc_z0", "fixed", "-bc_z1", "plate", "-bc_z1_displacement", "0,0,%r" % (-0.04 * strain),
                   "-load_steps", str(max(1, int(round(strain / 0.05))))]
        return options + (["-bc_z1_ramp", repr(ramp), "-ts_max_time", repr(2 * ramp)] if ramp else [])

    def free_vibration(E, nu):
        options = ["-material_E", repr(E), "-material_nu", repr(nu), "-initial_stretch", "0.01,0,0"]
        _, probe, _ = run(arguments.mss, directory, options + ["-ts_type", "verlet", "-ts_max_steps", "0"])
        limit = probe["stable_dt"]  # the estimated explicit (Verlet) limit
        return options, probe, limit

    for nu in (0.3, 0.45, 0.49, 0.499, 0.4999, 0.49999):
        material = ["-material_E", "20e3", "-material_nu", repr(nu)]
        record("nu", "compression 10 %% nu=%g" % nu, "static", material + compression(0.1))
        for integrator in ("default", "alpha2"):
            dt = ["-ts_dt", "1e-3"] if integrator == "alpha2" else []
            record("nu", "ramped compression 10 %% nu=%g" % nu, integrator, material + compression(0.1, 0.05) + dt)
        options, probe, limit = free_vibration(20e3, nu)
        e0 = energy(probe)
        record("nu", "free vibration nu=%g" % nu, "default", options + ["-ts_max_time", repr(400 * limit)],
               initial_energy=e0)
        record("nu", "free vibration nu=%g" % nu, "alpha2", options + ["-ts_max_time", repr(400 * limit), "-ts_dt",
                                                                       repr(10 * limit)], initial_energy=e0)

    for E in (1e3, 1e4, 1e5, 1e6, 1e7):
        options, probe, limit = free_vibration(E, 0.45)
        e0 = energy(probe)
        for integrator, dt in (("default", []), ("alpha2", ["-ts_dt", repr(10 * limit)])):
            record("E", "free vibration E=%g" % E, integrator, options + ["-ts_max_time", repr(400 * limit)] + dt,
                   initial_energy=e0)

    for strain in (0.1, 0.2, 0.3, 0.4, 0.5):
        for label, material in (("hybrid nu=0.3", ["-material_nu", "0.3"]),
                                ("hybrid nu=0.4999", ["-material_nu", "0.4999"]),
                                ("classical nu=0.4999", ["-material_nu", "0.4999", "-material_volume_correction",
                                                         "false"])):
            record("strain", "compression %d %% %s" % (100 * strain, label), "static",
                   material + ["-material_E", "20e3"] + compression(strain))

    for nu in (0.45, 0.4999):
        options, probe, limit = free_vibration(20e3, nu)
        e0 = energy(probe)
        for factor in (0.5, 0.9, 1.1, 2, 10, 100):
            for integrator in ("verlet", "alpha2", "bdf2", "beuler"):
                dt = factor * limit
                extra = ["-ts_dt", repr(dt), "-ts_max_time", repr(max(400 * limit, 20 * dt))]
                if integrator == "verlet" and factor > 0.5:
                    extra += ["-force_dt", "true"]
                record("dt", "free vibration nu=%g" % nu, integrator, options + extra, dt_factor=factor, initial_energy=e0)

    for nu in (0.45, 0.4999):
        for speed in (1.0, 10.0, 100.0):
            travel = 0.2 * 0.04
            duration = travel / speed
            options = ["-material_E", "20e3", "-material_nu", repr(nu), "-bc_z0", "fixed", "-bc_z1", "plate",
                       "-bc_z1_displacement", "0,0,%r" % -travel, "-bc_z1_ramp", repr(duration),
                       "-ts_max_time", repr(max(3 * duration, 0.01))]
            for integrator, dt in (("default", []), ("alpha2", ["-ts_dt", repr(duration / 20)])):
                record("impact", "plate at %g m/s nu=%g" % (speed, nu), integrator, options + dt)

    with open(os.path.join(arguments.out, "stability.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    print("| family | case | integrator | dt / limit | status (exit) | energy change | min V/V0 | steps | rejected |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        status = r["status"] if r["exit_code"] == 0 else "exit %d: %s" % (
            r["exit_code"], r["message"].split(" (summary in ")[0].replace("run failed: ", ""))
        print("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["family"], r["case"], r["integrator"], r["dt_factor"] or "-", status.replace("|", "/"),
            "%.1e" % r["energy_drift"] if r["energy_drift"] != "" else "-",
            "%.4f" % r["minimum_volume_ratio"] if r["minimum_volume_ratio"] != "" else "-", r["steps"],
            r["rejected_steps"]))


if __name__ == "__main__":
    main()
