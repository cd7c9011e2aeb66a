#!/usr/bin/python3
"""The explicit stable-step estimate of mss against the limit measured by bisection (the check
itself lives in python/mss_tools/stable_step.py, shared with the test suite).

    /usr/bin/python3 runs/stability_dt_limit.py MSS [MPIEXEC] [--steps N] [--iterations K] [--work DIR]
                                                [--ts_type verlet|implicit_volume]
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from mss_tools import stable_step  # noqa: E402

if __name__ == "__main__":
    stable_step.main()
