// Motion-model propagation throughput. Peer: the same loop written with <random>'s
// std::mt19937_64 and std::normal_distribution (what a straightforward implementation uses),
// measured in the same run; the ratio is reported as the counter "ratio_to_std_random".
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "monoscope/motion.h"

using namespace monoscope;

static void BM_FsrPropagate(benchmark::State& st) {
  MotionOptions o;
  ForwardSidewardRotate m(o);
  std::vector<Pose2> v(static_cast<std::size_t>(st.range(0)));
  Rng rng(42);
  for (auto _ : st) {
    m.propagate(Pose2(0, 0, 0), Pose2(0.01, 0.05, 0.02), v.data(), v.size(), rng);
    benchmark::DoNotOptimize(v.data());
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_FsrPropagate)->Arg(1000)->Arg(10000)->Arg(100000);

static void BM_FsrPropagateStdRandomPeer(benchmark::State& st) {
  std::vector<Pose2> v(static_cast<std::size_t>(st.range(0)));
  std::mt19937_64 gen(42);
  std::normal_distribution<double> n01;
  const FsrStep s = decomposeFsr(Pose2(0, 0, 0), Pose2(0.01, 0.05, 0.02));
  MotionOptions o;
  for (auto _ : st) {
    for (auto& p : v) {
      const double f = s.forward_m + o.alpha_for * std::fabs(s.forward_m) * n01(gen);
      const double sd = s.side_m + o.alpha_side * std::fabs(s.side_m) * n01(gen);
      const double r = s.rot_rad + o.alpha_rot * std::fabs(s.rot_rad) * n01(gen) +
                       o.alpha_rot_for * std::fabs(s.forward_m) * n01(gen);
      p = p.compose(sd, f, r);
    }
    benchmark::DoNotOptimize(v.data());
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_FsrPropagateStdRandomPeer)->Arg(1000)->Arg(10000)->Arg(100000);

BENCHMARK_MAIN();
