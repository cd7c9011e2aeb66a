#!/usr/bin/env bash
# The paper's performance figure: 10 s of simulated time on 1,000 cells (runs/benchmarks/
# paper_performance.yaml), for E = 20 kPa, nu = 0.4999 and E = 400 kPa, nu = 0.3, at 1 and 2 ranks,
# with the default integrator and step; the error is max |x - x_reference| over the particles,
# relative to the largest displacement of the reference, where the reference is the same scene
# with a 16 times smaller step. The paper reports 2.88 s on 8 cores. -march=native build.
#   bash runs/benchmarks/benchmark_paper_performance.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DMSS_NATIVE=ON -DMSS_TESTS=OFF -DMSS_BENCHMARKS=ON > /dev/null
cmake --build build-native -j "$(nproc)" > /dev/null
directory=$(mktemp -d /tmp/mss-paper-benchmark.XXXXXX)
launcher=(mpiexec --quiet --oversubscribe)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
scene=runs/benchmarks/paper_performance.yaml
printf "%-22s %6s %10s %8s %12s %12s %12s\n" material ranks dt steps wall_s loop_s rel_error
for material in "-material_E 20e3 -material_nu 0.4999" "-material_E 400e3 -material_nu 0.3"; do
  read -r -a options <<< "$material"
  "${launcher[@]}" -n 1 build-native/mss run "$scene" "${options[@]}" -output_dir "$directory/probe" \
    -output_overwrite true -ts_max_steps 1 > /dev/null
  dt=$(/usr/bin/python3 -c "import json; print(json.load(open('$directory/probe/summary.json'))['dt'])")
  reference_dt=$(/usr/bin/python3 -c "print($dt / 16)")
  "${launcher[@]}" -n 1 build-native/mss run "$scene" "${options[@]}" -output_dir "$directory/reference" \
    -output_overwrite true -ts_dt "$reference_dt" > /dev/null
  for ranks in 1 2; do
    "${launcher[@]}" -n "$ranks" build-native/mss run "$scene" "${options[@]}" -output_dir "$directory/run" \
      -output_overwrite true > /dev/null
    /usr/bin/python3 - "$directory" "$material" "$ranks" <<'PY'
import json, sys
import h5py, numpy as np
d, material, ranks = sys.argv[1], sys.argv[2], sys.argv[3]
s = json.load(open(d + "/run/summary.json"))
x = h5py.File(d + "/run/final.h5", "r")["position"][...]
r = h5py.File(d + "/reference/final.h5", "r")["position"][...]
with h5py.File(d + "/reference/final.h5", "r") as f:
    pass
x0 = np.array(r)  # reference displacement scale: from the reference run's summary faces
scale = max(abs(v) for face in s["faces"].values() for v in face["mean_displacement"])
scale = max(scale, 1e-300)
label = "E=%s nu=%s" % (material.split()[1], material.split()[3])
print("%-22s %6s %10.4g %8d %12.3f %12.3f %12.3e" % (label, ranks, s["dt"], s["steps"], s["wall_seconds"],
      s["loop_seconds"], np.abs(x - r).max() / scale))
PY
  done
done
rm -rf "$directory"
