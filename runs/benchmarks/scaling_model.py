#!/usr/bin/python3
"""Projected parallel efficiency of explicit mss steps at rank counts past this machine.

Model (per explicit step, per rank, the slowest rank sets the pace):
    T(P) = t_p * N / P  +  E * (L * m + c * g_max(P))
    g_max(P) = beta * n_c^(2/3),   n_c = N / P cells per rank,   efficiency = t_p N / P / T(P)
with E = 2 ghost exchanges per step (positions forward, forces back), m neighbour messages per
exchange, L the per-message latency, c the cost per ghost particle and exchange (24 bytes, packing,
waiting), t_p the compute time per particle-step, beta the ghost coefficient of the largest rank.

Default constants: measured on this 2-core machine on 2026-12-13 (see docs/performance.md for the
commands): t_p = 45.8 ns (1,000,000 particles, 2 ranks, velocity Verlet, nu = 0.4999), c = 56 ns per
ghost and exchange (fit of MssGhostExchange time at 476, 1,441 and 5,691 ghosts, 2 ranks, through
shared memory, imbalance waiting included), beta = 4.8 (mean ghosts / n_c^(2/3) measured 0.95, 1.5,
1.9, 2.4 at 2, 4, 8, 16 ranks, tending to 3 for a subdomain surrounded on all sides; times the
measured max/mean ratio 1.6 at 16 ranks). L = 2 us and m = 26 neighbours are assumptions for a
cluster interconnect, not measured here.

    /usr/bin/python3 runs/benchmarks/scaling_model.py [--tp 45.8e-9] [--c 56e-9] [--beta 4.8] [--latency 2e-6]
"""
import argparse


def efficiency(particles, ranks, arguments):
    cells = particles / ranks
    ghosts = arguments.beta * cells ** (2.0 / 3.0)
    compute = arguments.tp * cells
    exchange = 2 * (arguments.latency * arguments.neighbours + arguments.c * ghosts)
    return compute / (compute + exchange), compute, exchange, ghosts


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tp", type=float, default=45.8e-9)
    parser.add_argument("--c", type=float, default=56e-9)
    parser.add_argument("--beta", type=float, default=4.8)
    parser.add_argument("--latency", type=float, default=2e-6)
    parser.add_argument("--neighbours", type=int, default=26)
    arguments = parser.parse_args()
    print("| scaling | particles | ranks | cells/rank | ghosts (largest rank) | compute (ms) | exchange (ms) | efficiency |")
    print("|---|---|---|---|---|---|---|---|")
    for label, particles_of in (("strong", lambda p: 1e7), ("strong", lambda p: 1e8), ("weak", lambda p: 5e5 * p)):
        for ranks in (64, 512, 4096):
            n = particles_of(ranks)
            e, compute, exchange, ghosts = efficiency(n, ranks, arguments)
            print("| %s | %.3g | %d | %.0f | %.0f | %.3f | %.3f | %.0f %% |" % (
                label, n, ranks, n / ranks, ghosts, compute * 1e3, exchange * 1e3, 100 * e))


if __name__ == "__main__":
    main()
