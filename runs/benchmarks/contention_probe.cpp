// How much two processes on this machine slow each other down, with no MPI and no shared data
// between them: the ceiling of any 2-rank parallel efficiency measured here. Two kernels:
//   compute: 64 independent multiply-add chains (registers and L1 cache, no memory traffic);
//   triad:   a[i] = b[i] + 3 c[i] over three arrays of 20 million doubles (480 MB of traffic per
//            pass, STREAM's triad).
// Prints the mean and best rate over the repetitions. runs/benchmarks/machine_contention.sh runs
// each alone and then two at once. Asserts nothing.
//   build-native/mss-contention-probe compute|triad [REPETITIONS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

double Seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// One pass of the compute kernel: `iterations` multiply-adds on each of 64 chains; returns the flops.
double ComputePass(std::vector<double> &chains, long iterations) {
  const double factor = 0.999999999, offset = 1e-9;
  double *values = chains.data();
  for (long r = 0; r < iterations; ++r)
    for (int i = 0; i < 64; ++i)
      values[i] = values[i] * factor + offset;
  return 2.0 * 64.0 * (double)iterations;
}

} // namespace

int main(int argc, char **argv) {
  if (argc < 2 || (std::strcmp(argv[1], "compute") != 0 && std::strcmp(argv[1], "triad") != 0)) {
    std::fprintf(stderr, "usage: mss-contention-probe compute|triad [REPETITIONS]\n");
    return 2;
  }
  const bool compute = std::strcmp(argv[1], "compute") == 0;
  char *end = nullptr;
  const long repetitions = argc > 2 ? std::strtol(argv[2], &end, 10) : 40;
  if (repetitions < 1 || repetitions > 1000000 || (end && *end != '\0')) {
    std::fprintf(stderr, "mss-contention-probe: REPETITIONS must be an integer from 1 to 1000000, got '%s'\n",
                 argv[2]);
    return 2;
  }
  double best = 1e300, total = 0, amount = 0, check = 0;
  if (compute) {
    std::vector<double> chains(64);
    for (int i = 0; i < 64; ++i)
      chains[i] = 1.0 + 1e-9 * i;
    for (long r = 0; r < repetitions; ++r) {
      const double start = Seconds();
      amount = ComputePass(chains, 20000000);
      const double seconds = Seconds() - start;
      best = std::min(best, seconds);
      total += seconds;
    }
    for (double v : chains)
      check += v;
  } else {
    const long n = 20000000;
    std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
    amount = 24.0 * (double)n;
    for (long r = 0; r < repetitions; ++r) {
      const double start = Seconds();
      double *x = a.data();
      const double *y = b.data(), *z = c.data();
      for (long i = 0; i < n; ++i)
        x[i] = y[i] + 3.0 * z[i];
      const double seconds = Seconds() - start;
      best = std::min(best, seconds);
      total += seconds;
    }
    check = a[n / 2];
  }
  std::printf("%s: mean %.2f, best %.2f %s over %ld repetitions (check %g)\n", argv[1],
              amount * (double)repetitions / total * 1e-9, amount / best * 1e-9, compute ? "Gflop/s" : "GB/s",
              repetitions, check);
  return 0;
}
