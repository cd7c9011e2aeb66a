#!/usr/bin/env bash
# run_if_cpu_supports.sh FLAG PROGRAM [ARGS...]: runs PROGRAM when /proc/cpuinfo lists FLAG, else
# reports the skip with exit code 77 (CTest's SKIP_RETURN_CODE of the simd.* tests).
flag=$1
shift
if grep -qw "$flag" /proc/cpuinfo; then
  exec "$@"
fi
echo "skipped: this processor has no $flag"
exit 77
