#!/usr/bin/env bash
# Cost per frame of the ParaView output as the series grows: a 4x4x4-cell block with a frame at
# every step, 400 and then 4000 frames, one rank; prints the wall time per frame of each run (the
# run's time with frames minus the same run without, over the frame count). Constant per frame
# when the index is appended in place.
#   bash runs/benchmarks/benchmark_frames.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DMSS_NATIVE=ON -DMSS_TESTS=OFF -DMSS_BENCHMARKS=ON > /dev/null
cmake --build build-native -j "$(nproc)" > /dev/null
directory=$(mktemp -d /tmp/mss-frames-benchmark.XXXXXX)
launcher=(mpiexec --quiet -n 1)
[ "$(id -u)" = 0 ] && launcher+=(--allow-run-as-root)
seconds() { # steps output_interval -> wall seconds of the run
  rm -rf "$directory/run"
  "${launcher[@]}" build-native/mss run -lattice_cells 4,4,4 -ts_dt 1e-5 -ts_max_time "$(awk "BEGIN { print $1 * 1e-5 }")" \
    -output_interval "$2" -output_dir "$directory/run" -progress_interval 0 > /dev/null
  /usr/bin/python3 -c "import json; print(json.load(open('$directory/run/summary.json'))['wall_seconds'])"
}
for frames in 400 4000; do
  with=$(seconds "$frames" 1e-5)
  without=$(seconds "$frames" 0)
  awk -v f="$frames" -v a="$with" -v b="$without" \
    'BEGIN { printf "%5d frames: %.3f s with frames, %.3f s without: %.3f ms per frame\n", f, a, b, (a - b) / f * 1e3 }'
done
rm -rf "$directory"
