// FastSLAM per-frame time: predict, 300 bearing observations of mapped landmarks (per-particle
// EKF updates and weights), path record, and resampling at every frame (threshold 1), for
// N = 50, 100, 500 particles. In the same run, for each N:
//   * ours at M = 100 and at M = 10^4 landmarks (the O(N log M) claim: growth = M10000/M100,
//     goal <= 2);
//   * the peer: the same filter whose resampling deep-copies every particle's map (what a
//     filter without shared copy-on-write maps does), at M = 10^4; naive_over_ours = its time
//     over ours at the same M.
// Feature extraction and association are not included (known ids).
//
// BM_SlamCandidateSightings: what per-particle candidates cost (slam_candidates = particle, the
// MRCLAM preset) against shared ones (the peer, in the same run): frames of 30 sightings of
// candidates (ids 0..29, 100 hypotheses each, re-made when dropped after slam_cand_max_frames),
// predict and resampling included, N = 100 and 1000. particle_over_shared = the ratio.
//
// BM_SlamCameraFrame: the whole camera-log frame without feature extraction, on the simulator's
// camera loop (640x480, U-SURF 300 keypoints a frame, eval/slam_camera.json; the log is made
// once into the demo cache): prediction, the Hungarian association of the ~300 features with
// the landmarks and candidates in view, the per-particle pixel EKF updates and weights, the
// candidates' histograms, resampling. Mean over frames 20-79 (the map then holds ~500
// landmarks). Peer, in the same run: the same pipeline whose resampling deep-copies every map
// (naive_over_ours).
#include <chrono>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "monoscope/simulator.h"
#include "monoscope/slam.h"

using namespace monoscope;

namespace {

SlamFilter makeFilter(int n, int m, bool naive) {
  SlamOptions o;
  o.slam_particles = n;
  o.slam_resample_threshold = 1.0;
  MotionOptions mo;
  SlamFilter f(o, mo, 42);
  f.init(Pose2(0, 0, 0), 0.0);
  SlamMap map;
  for (int id = 0; id < m; ++id) {
    SlamLandmark l;
    l.id = id;
    l.mean = Eigen::Vector3d(20.0 * std::cos(id * 0.37), 20.0 * std::sin(id * 0.37), 0.0);
    l.cov = Eigen::Matrix3d::Identity() * 0.05;
    map.set(l);
  }
  for (auto& pm : f.state().maps) pm = map;
  f.setDeepCopyOnResample(naive);
  return f;
}

double frame(SlamFilter& f, int m, Rng& rng, int k) {
  static const BearingSensor s{3.14159, 0.0, 0.0};
  std::vector<std::pair<double, int>> z;
  z.reserve(300);
  for (int j = 0; j < 300; ++j)
    z.emplace_back(rng.uniform(-0.5, 0.5), static_cast<int>(rng.below(static_cast<std::uint64_t>(m))));
  const auto t0 = std::chrono::steady_clock::now();
  f.predict(Pose2(0, 0, 0), Pose2(0.0, 0.05, 0.01), 0.1);
  f.observe(z, s, nullptr);
  f.recordPaths(k);
  f.maybeResample();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_SlamFrame(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  SlamFilter small = makeFilter(n, 100, false);
  SlamFilter big = makeFilter(n, 10000, false);
  SlamFilter naive = makeFilter(n, 10000, true);
  Rng r1(1), r2(1), r3(1);
  double tSmall = 0, tBig = 0, tNaive = 0;
  int k = 0;
  for (auto _ : st) {
    tSmall += frame(small, 100, r1, k);
    const double b = frame(big, 10000, r2, k);
    tBig += b;
    tNaive += frame(naive, 10000, r3, k);
    ++k;
    st.SetIterationTime(b);
  }
  st.counters["ours_ms_M100"] = 1e3 * tSmall / k;
  st.counters["ours_ms_M10000"] = 1e3 * tBig / k;
  st.counters["growth_M10000_over_M100"] = tBig / tSmall;
  st.counters["naive_ms_M10000"] = 1e3 * tNaive / k;
  st.counters["naive_over_ours"] = tNaive / tBig;
}

double candidateFrames(int n, const char* mode) {
  SlamOptions o;
  o.slam_particles = n;
  o.slam_candidates = mode;
  o.slam_hyp_max_depth = 10.0;
  o.slam_cand_max_frames = 30;
  SlamFilter f(o, MotionOptions{}, 42);
  f.init(Pose2(0, 0, 0), 0.0);
  static const BearingSensor s{3.14159, 0.0, 0.0};
  Pose2 odom(0, 0, 0);
  double sec = 0.0;
  const int frames = 60;
  for (int k = 0; k < frames; ++k) {
    std::vector<std::pair<double, int>> z;
    for (int j = 0; j < 30; ++j) {
      // Landmarks on a circle of 5 m around the start, seen from the moving robot.
      const Eigen::Vector2d L(5.0 * std::cos(0.2 * j), 5.0 * std::sin(0.2 * j));
      z.emplace_back(s.bearing(odom, L), j);
    }
    const Pose2 next = odom.compose(0.0, 0.05, 0.02);
    const auto t0 = std::chrono::steady_clock::now();
    f.predict(odom, next, 0.1);
    f.observe(z, s, nullptr);
    f.recordPaths(k);
    f.maybeResample();
    sec += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    odom = next;
  }
  return 1e3 * sec / frames;
}

void BM_SlamCandidateSightings(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  double part = 0, shared = 0;
  for (auto _ : st) {
    part = candidateFrames(n, "particle");
    shared = candidateFrames(n, "shared");
    st.SetIterationTime(part / 1e3);
  }
  st.counters["particle_ms"] = part;
  st.counters["shared_ms"] = shared;
  st.counters["particle_over_shared"] = part / shared;
}

const Dataset& cameraLog() {
  static const std::unique_ptr<Dataset> d = [] {
    ParamSet p;
    p.setOrThrow("sim_bearings", "false");
    p.setOrThrow("sim_frames", 80.0);
    return openDataset(ensureDemoLog(p));
  }();
  return *d;
}

// Mean per-frame time without extraction over frames 20..79 (ms).
double cameraRun(int n, bool naive) {
  ParamSet p;
  p.setOrThrow("slam_particles", static_cast<double>(n));
  p.setOrThrow("slam_pixel_sigma", 2.0);
  p.setOrThrow("slam_weight_pixel_sigma", 4.0);
  p.setOrThrow("slam_hyp_max_depth", 10.0);
  p.setOrThrow("slam_hyp_spacing", "inverse");
  p.setOrThrow("match_w_space", 0.2);
  SlamRunner r(cameraLog(), p);
  r.setDeepCopyOnResample(naive);
  double sum = 0.0;
  int frames = 0;
  while (!r.done()) {
    const SlamFrameResult f = r.stepNext();
    if (f.frame < 20) continue;
    sum += f.timing.total_ms - f.timing.extract_ms;
    ++frames;
  }
  return sum / frames;
}

void BM_SlamCameraFrame(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  cameraLog();
  double ours = 0, naive = 0;
  int k = 0;
  for (auto _ : st) {
    const double o = cameraRun(n, false);
    ours += o;
    naive += cameraRun(n, true);
    ++k;
    st.SetIterationTime(o / 1e3);
  }
  st.counters["ours_ms_per_frame"] = ours / k;
  st.counters["naive_ms_per_frame"] = naive / k;
  st.counters["naive_over_ours"] = naive / ours;
}

// Issue 26, goal 1: 1000 particles x 300 observations at most 33 ms a frame, 10^4 particles at
// most 10 times that. Both filters at M = 10^4 landmarks, frames interleaved in the same
// iterations (same load); counters ms_1000, ms_10000 and ratio_10000_over_1000 (goal <= 10).
// The deep-copy peer of BM_SlamFrame is not run here: a copy of 10^4 maps of 10^4 landmarks per
// frame needs several GB.
void BM_SlamFrameGoal(benchmark::State& st) {
  SlamFilter a = makeFilter(1000, 10000, false);
  SlamFilter b = makeFilter(10000, 10000, false);
  Rng r1(1), r2(1);
  double ta = 0, tb = 0;
  int k = 0;
  for (auto _ : st) {
    const double x = frame(a, 10000, r1, k);
    ta += x;
    tb += frame(b, 10000, r2, k);
    ++k;
    st.SetIterationTime(x);
  }
  st.counters["ms_1000"] = 1e3 * ta / k;
  st.counters["ms_10000"] = 1e3 * tb / k;
  st.counters["ratio_10000_over_1000"] = tb / ta;
}

}  // namespace

BENCHMARK(BM_SlamCameraFrame)
    ->ArgNames({"particles"})
    ->Arg(50)
    ->Arg(100)
    ->Arg(500)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_SlamCandidateSightings)
    ->ArgNames({"particles"})
    ->Arg(100)
    ->Arg(1000)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_SlamFrame)
    ->ArgNames({"particles"})
    ->Arg(50)
    ->Arg(100)
    ->Arg(500)
    ->Iterations(20)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_SlamFrameGoal)->Iterations(10)->UseManualTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
