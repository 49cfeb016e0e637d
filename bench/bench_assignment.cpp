// Assignment solver speed. Peer: scipy.optimize.linear_sum_assignment, measured in the same run
// on the same matrices by bench/assignment_vs_scipy.py, which writes nothing itself: it asks
// this binary for the matrices (--write-matrices DIR: raw float64, row-major, from our
// deterministic Rng), times scipy on them, runs the benchmarks below and prints the ratios.
//
//   dense/N      N x N, uniform [0, 1), N = 100, 300, 500, 1000
//   gated/300    300 x 300 "landmarks vs features": 300 points in a 640 x 480 image, each
//                predicted with 5 px noise, cost = descriptor-like U[0, 1) + 0.02 * Mahalanobis
//                squared, gated at chi2 = 9.21 (+inf beyond); the true pair is always allowed
//                so that scipy (which rejects infeasible matrices) can solve it too.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "monoscope/assignment.h"
#include "monoscope/rng.h"

using namespace monoscope;

namespace {

CostMatrix denseMatrix(int n) {
  Rng rng(1000 + static_cast<std::uint64_t>(n));
  CostMatrix c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = rng.uniform();
  return c;
}

CostMatrix gatedMatrix(int n) {
  Rng rng(2000 + static_cast<std::uint64_t>(n));
  std::vector<double> px(static_cast<std::size_t>(n)), py(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    px[static_cast<std::size_t>(i)] = rng.uniform(0.0, 640.0);
    py[static_cast<std::size_t>(i)] = rng.uniform(0.0, 480.0);
  }
  const double sigma = 5.0, meas = 1.0, var = sigma * sigma + meas * meas;
  std::vector<double> zx(static_cast<std::size_t>(n)), zy(static_cast<std::size_t>(n)),
      fx(static_cast<std::size_t>(n)), fy(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    zx[k] = px[k] + rng.gaussian(sigma);
    zy[k] = py[k] + rng.gaussian(sigma);
    fx[k] = px[k] + rng.gaussian(meas);
    fy[k] = py[k] + rng.gaussian(meas);
  }
  CostMatrix c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
      const double dx = fx[b] - zx[a], dy = fy[b] - zy[a];
      const double m2 = (dx * dx + dy * dy) / var;
      const double d = rng.uniform();
      c(i, j) = (m2 > 9.21 && i != j) ? kForbiddenCost : d + 0.02 * m2;
    }
  return c;
}

void writeMatrix(const std::string& path, const CostMatrix& c) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(c.data()),
          static_cast<std::streamsize>(sizeof(double) * static_cast<std::size_t>(c.size())));
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

void run(benchmark::State& st, const CostMatrix& c) {
  AssignmentResult r;
  for (auto _ : st) {
    r = solveAssignment(c);
    benchmark::DoNotOptimize(r.row_to_col.data());
  }
  st.counters["total_cost"] = r.total_cost;
  st.counters["components"] = r.components;
}

void BM_Dense(benchmark::State& st) {
  static std::vector<CostMatrix> cache(1001);
  const int n = static_cast<int>(st.range(0));
  if (cache[static_cast<std::size_t>(n)].size() == 0) cache[static_cast<std::size_t>(n)] = denseMatrix(n);
  run(st, cache[static_cast<std::size_t>(n)]);
}
BENCHMARK(BM_Dense)->Arg(100)->Arg(300)->Arg(500)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_Gated(benchmark::State& st) {
  static const CostMatrix c = gatedMatrix(300);
  run(st, c);
}
BENCHMARK(BM_Gated)->Arg(300)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--write-matrices") == 0 && k + 1 < argc) {
      const std::string dir = argv[k + 1];
      for (int n : {100, 300, 500, 1000}) writeMatrix(dir + "/dense_" + std::to_string(n) + ".f64", denseMatrix(n));
      writeMatrix(dir + "/gated_300.f64", gatedMatrix(300));
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
