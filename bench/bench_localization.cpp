// MCL update time per frame at 10^3, 10^4, 10^5 particles, on frames shaped like MRCLAM's
// bearing frames (one motion step of 0.2 s, 3 bearings of known landmarks, resampling
// when due), against a peer measured in the same run: the same update written naively, with
// an array of structs (std::vector<Particle> holding pose and weight), linear weights
// normalised every observation, std::exp per particle and multinomial resampling through
// std::upper_bound, single-threaded. The ratio peer / ours is reported as a counter.
//
// BM_MclThreads: our filter on 2 threads against itself on 1 thread (the peer), frames
// interleaved in one run so both see the same load; one_over_two = 1-thread time / 2-thread
// time (wall clock). The goal (issue 26): >= 1.0 always, >= 1.6 at 10^5 particles on an idle
// machine. The two filters' particles are compared after the run: the thread count must not
// change the result (error_label "DIFFER" otherwise).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "monoscope/localization.h"

using namespace monoscope;

namespace {

struct Frame3 {
  Pose2 o0, o1;
  std::vector<MclBearing> z;
};

// A fixed sequence of frames: a robot driving a circle, seeing 3 of 5 landmarks.
std::vector<Frame3> makeFrames() {
  std::vector<Frame3> fr;
  const Eigen::Vector2d L[5] = {{3, 0}, {3, 0.2}, {0, 4}, {-3, 0}, {0, -4}};
  BearingSensor bs;
  Rng rng(1);
  Pose2 prev(0, 0, 0);
  for (int k = 1; k <= 64; ++k) {
    const Pose2 cur = prev.compose(0.0, 0.02, 0.01);
    Frame3 f{prev, cur, {}};
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector2d& l = L[(k + j) % 5];
      f.z.push_back({wrapPi(bs.bearing(cur, l) + rng.gaussian(0.01)), l});
    }
    fr.push_back(f);
    prev = cur;
  }
  return fr;
}

MclOptions options(long n, int threads) {
  MclOptions o;
  o.mcl_particles = static_cast<int>(n);
  o.mcl_kld_min_particles = 1;
  o.mcl_threads = threads;
  o.mcl_bearing_sigma = 0.05;
  o.mcl_init_sigma_xy = 0.3;
  o.mcl_init_sigma_beta = 0.2;
  return o;
}

MotionOptions motion() {
  MotionOptions m;
  m.alpha_for = m.alpha_side = m.alpha_rot = 0.5;
  m.alpha_rot_for = 0.3;
  return m;
}

double runOurs(MclFilter& f, const std::vector<Frame3>& fr, std::size_t& k) {
  const Frame3& x = fr[k++ % fr.size()];
  BearingSensor bs;
  const auto t0 = std::chrono::steady_clock::now();
  f.predict(x.o0, x.o1, 0.2);
  f.updateBearings(x.z, bs);
  int inj;
  f.finishFrame(MclBounds{-5, 5, -5, 5}, {}, &inj);
  benchmark::DoNotOptimize(f.state().particles.data());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---- the naive peer ----
struct Particle {
  Pose2 pose;
  double w;
};

double runNaive(std::vector<Particle>& P, const MotionModel& m, Rng& rng,
                const std::vector<Frame3>& fr, std::size_t& k) {
  const Frame3& x = fr[k++ % fr.size()];
  BearingSensor bs;
  const double sig = 0.05, wOut = 0.05, U = 1.2;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto& p : P) p.pose = m.sample(p.pose, x.o0, x.o1, rng);
  for (const auto& z : x.z) {
    double sum = 0;
    for (auto& p : P) {
      const double e = wrapPi(z.bearing_rad - bs.bearing(p.pose, z.landmark));
      p.w *= (1 - wOut) * std::exp(-0.5 * e * e / (sig * sig)) / (std::sqrt(2 * kPi) * sig) +
             wOut / U;
      sum += p.w;
    }
    for (auto& p : P) p.w /= sum;
  }
  double s2 = 0;
  for (const auto& p : P) s2 += p.w * p.w;
  if (1.0 / s2 < 0.5 * static_cast<double>(P.size())) {
    std::vector<double> cum(P.size());
    double c = 0;
    for (std::size_t i = 0; i < P.size(); ++i) cum[i] = (c += P[i].w);
    std::vector<Particle> Q(P.size());
    for (auto& q : Q) {
      const auto it = std::upper_bound(cum.begin(), cum.end(), rng.uniform() * c);
      q = P[std::min<std::size_t>(static_cast<std::size_t>(it - cum.begin()), P.size() - 1)];
      q.w = 1.0 / static_cast<double>(P.size());
    }
    P.swap(Q);
  }
  benchmark::DoNotOptimize(P.data());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Alternating frames of ours and the peer, so both see the same machine load.
void BM_MclFrame(benchmark::State& st) {
  const long n = st.range(0);
  const int threads = static_cast<int>(st.range(1));
  const std::vector<Frame3> fr = makeFrames();
  MclFilter f(options(n, threads), motion(), 42);
  f.initTracking({0, 0, 0});
  const auto model = makeMotionModel(motion());
  std::vector<Particle> P(static_cast<std::size_t>(n));
  Rng rng(42), init(43);
  for (auto& p : P) {
    p.pose = {init.gaussian(0.3), init.gaussian(0.3), wrapTwoPi(init.gaussian(0.2))};
    p.w = 1.0 / static_cast<double>(n);
  }
  std::size_t k1 = 0, k2 = 0;
  double ours = 0, peer = 0;
  long frames = 0;
  for (auto _ : st) {
    const double a = runOurs(f, fr, k1);
    const double b = runNaive(P, *model, rng, fr, k2);
    ours += a;
    peer += b;
    ++frames;
    st.SetIterationTime(a);
  }
  st.counters["ours_ms_per_frame"] = 1e3 * ours / static_cast<double>(frames);
  st.counters["naive_aos_ms_per_frame"] = 1e3 * peer / static_cast<double>(frames);
  st.counters["naive_over_ours"] = peer / ours;
}

// 1 thread (the peer) against 2 threads, alternating frames; wall-clock time per frame.
void BM_MclThreads(benchmark::State& st) {
  const long n = st.range(0);
  const std::vector<Frame3> fr = makeFrames();
  MclFilter one(options(n, 1), motion(), 42), two(options(n, 2), motion(), 42);
  one.initTracking({0, 0, 0});
  two.initTracking({0, 0, 0});
  std::size_t k1 = 0, k2 = 0;
  double t1 = 0, t2 = 0;
  long frames = 0;
  for (auto _ : st) {
    // Alternate which runs first, so neither gets the warmer cache every time.
    double a, b;
    if (frames % 2 == 0) {
      a = runOurs(one, fr, k1);
      b = runOurs(two, fr, k2);
    } else {
      b = runOurs(two, fr, k2);
      a = runOurs(one, fr, k1);
    }
    t1 += a;
    t2 += b;
    ++frames;
    st.SetIterationTime(b);
  }
  st.counters["one_thread_ms_per_frame"] = 1e3 * t1 / static_cast<double>(frames);
  st.counters["two_threads_ms_per_frame"] = 1e3 * t2 / static_cast<double>(frames);
  st.counters["one_over_two"] = t1 / t2;
  const auto& p1 = one.state().particles;
  const auto& p2 = two.state().particles;
  bool same = p1.size() == p2.size();
  for (std::size_t i = 0; same && i < p1.size(); ++i)
    same = p1[i].x == p2[i].x && p1[i].y == p2[i].y && p1[i].beta == p2[i].beta;
  if (!same) st.SetLabel("DIFFER: 1 and 2 threads gave different particles");
}

}  // namespace

BENCHMARK(BM_MclThreads)
    ->ArgNames({"particles"})
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_MclFrame)
    ->ArgNames({"particles", "threads"})
    ->Args({1000, 1})
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
