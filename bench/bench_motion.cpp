// Motion-model propagation throughput. Peer: the same loop written with <random>'s
// std::mt19937_64 and std::normal_distribution (what a straightforward implementation uses),
// measured in the same run: BM_FsrPropagateVsStdRandom interleaves the two and reports the
// counter "ratio_to_std_random" (ours / peer). The two separate benchmarks stay for throughput.
#include <chrono>
#include <cmath>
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

// The peer's loop: the same draws as ForwardSidewardRotate::propagate, from <random>.
static void stdRandomPropagate(std::vector<Pose2>& v, std::mt19937_64& gen,
                               std::normal_distribution<double>& n01, const FsrStep& s,
                               const MotionOptions& o) {
  for (auto& p : v) {
    const double f = s.forward_m + o.alpha_for * std::fabs(s.forward_m) * n01(gen);
    const double sd = s.side_m + o.alpha_side * std::fabs(s.side_m) * n01(gen);
    const double r = s.rot_rad + o.alpha_rot * std::fabs(s.rot_rad) * n01(gen) +
                     o.alpha_rot_for * std::fabs(s.forward_m) * n01(gen);
    p = p.compose(sd, f, r);
  }
}

static void BM_FsrPropagateStdRandomPeer(benchmark::State& st) {
  std::vector<Pose2> v(static_cast<std::size_t>(st.range(0)));
  std::mt19937_64 gen(42);
  std::normal_distribution<double> n01;
  const FsrStep s = decomposeFsr(Pose2(0, 0, 0), Pose2(0.01, 0.05, 0.02));
  MotionOptions o;
  for (auto _ : st) {
    stdRandomPropagate(v, gen, n01, s, o);
    benchmark::DoNotOptimize(v.data());
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
BENCHMARK(BM_FsrPropagateStdRandomPeer)->Arg(1000)->Arg(10000)->Arg(100000);

// Ours and the peer interleaved in the same iterations (each timed on its own), so both see
// the same machine load: counters ours_ns, peer_ns (per particle) and ratio_to_std_random =
// ours / peer (below 1: ours is faster). Allocation-free loops: the allocator's state does not
// enter either figure (bench/README.md).
static void BM_FsrPropagateVsStdRandom(benchmark::State& st) {
  MotionOptions o;
  ForwardSidewardRotate m(o);
  const std::size_t n = static_cast<std::size_t>(st.range(0));
  std::vector<Pose2> a(n), b(n);
  Rng rng(42);
  std::mt19937_64 gen(42);
  std::normal_distribution<double> n01;
  const FsrStep s = decomposeFsr(Pose2(0, 0, 0), Pose2(0.01, 0.05, 0.02));
  double ours = 0.0, peer = 0.0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    m.propagate(Pose2(0, 0, 0), Pose2(0.01, 0.05, 0.02), a.data(), n, rng);
    benchmark::DoNotOptimize(a.data());
    const auto t1 = std::chrono::steady_clock::now();
    stdRandomPropagate(b, gen, n01, s, o);
    benchmark::DoNotOptimize(b.data());
    const auto t2 = std::chrono::steady_clock::now();
    const double to = std::chrono::duration<double>(t1 - t0).count();
    ours += to;
    peer += std::chrono::duration<double>(t2 - t1).count();
    st.SetIterationTime(to);
  }
  const double k = static_cast<double>(st.iterations()) * static_cast<double>(n);
  st.counters["ours_ns"] = 1e9 * ours / k;
  st.counters["peer_ns"] = 1e9 * peer / k;
  st.counters["ratio_to_std_random"] = peer > 0.0 ? ours / peer : 0.0;
}
BENCHMARK(BM_FsrPropagateVsStdRandom)->Arg(1000)->Arg(10000)->Arg(100000)->UseManualTime();

BENCHMARK_MAIN();
