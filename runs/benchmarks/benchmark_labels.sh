#!/usr/bin/env bash
# The explicit step with per-cell materials against one material, on the same 39^3-cell lattice
# (runs/benchmarks/explicit_step.yaml: 64,000 particles, nu = 0.4999, velocity Verlet, 1000 steps)
# with the README's build (build/), one rank. Variants: the box of one material; a label map
# with a stiff sphere (10 E, radius a quarter of the edge) at the centre ("inclusion"); a label
# map whose upper half is the stiff material ("layers": a whole cross-section of interface cells).
# REPEATS alternating runs of each (default 3); the fastest of each is the figure, every run is
# printed, then each variant's cost relative to one material.
#   bash runs/benchmarks/benchmark_labels.sh [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/../.."
repeats=${1:-3}
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || { echo "benchmark_labels: REPEATS must be a positive integer, got '$repeats'" >&2; exit 2; }
[ -f build/CMakeCache.txt ] || { echo "benchmark: build/ not found: make the README's build first (bash .ci/setup)" >&2; exit 2; }
cmake --build build -j "$(nproc)" --target mss > /dev/null
directory=$(mktemp -d /tmp/mss-labels-benchmark.XXXXXX)
launcher=(mpiexec --quiet -n 1)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
/usr/bin/python3 runs/labels/make_label_maps.py inclusion "$directory/inclusion.h5" --cells 39,39,39 > /dev/null
/usr/bin/python3 - "$directory/layers.h5" <<'PY'
import sys, h5py, numpy as np
labels = np.ones((39, 39, 39), dtype=np.uint8)
labels[:, :, 20:] = 2
h5py.File(sys.argv[1], "w").create_dataset("labels", data=labels)
PY
declare -A options=(
  [one]=""
  [inclusion]="-lattice_labels $directory/inclusion.h5 -material_label_1_E 20e3 -material_label_2_E 200e3"
  [layers]="-lattice_labels $directory/layers.h5 -material_label_1_E 20e3 -material_label_2_E 200e3"
)
# ns per particle-step of TSStep for one run of a variant
mss_run() {
  rm -rf "$directory/mss"
  # shellcheck disable=SC2086
  "${launcher[@]}" build/mss run runs/benchmarks/explicit_step.yaml -output_dir "$directory/mss" \
    -log_view ${options[$1]} > "$directory/mss.txt"
  /usr/bin/python3 - "$directory" <<'PY'
import json, re, sys
d = sys.argv[1]
summary = json.load(open(d + "/mss/summary.json"))
log = open(d + "/mss.txt").read()
m = re.search(r"^TSStep\s+(\d+)\s+\S+\s+(\S+)", log, re.M)
print("%.2f" % (float(m.group(2)) / int(m.group(1)) / summary["particles"] * 1e9))
PY
}
declare -A best
for run in $(seq "$repeats"); do
  line="run $run:"
  for variant in one inclusion layers; do
    value=$(mss_run "$variant")
    line="$line $variant $value"
    if [ -z "${best[$variant]:-}" ] || awk "BEGIN { exit !($value < ${best[$variant]}) }"; then best[$variant]=$value; fi
  done
  echo "$line ns per particle-step"
done
for variant in one inclusion layers; do
  /usr/bin/python3 -c "print('%-9s: %s ns per particle-step, fastest of $repeats (%+.1f %% against one material)' % ('$variant', '${best[$variant]}', 100 * (${best[$variant]} / ${best[one]} - 1)))"
done
rm -rf "$directory"
