// The end-of-run bundle adjustment (slam_refine.h) on a revisited scene, the case that made it
// grow super-linearly: a camera driving K frames round a circle of radius 3 m (330 frames a
// lap, as the simulator's camera loop), 600 points round it, every point in view within 6 m
// observed with 0.5 px noise (~100 pixel factors a frame, as the loop's runs); the path given
// drifts 0.02 degrees a frame in heading, the points are off by up to 0.1 m. K = 1000, 2000 and
// 10^4 frames.
//   * ours: the default options (windows of max_window_frames = 1000, dense solve above 400
//     free frames);
//   * the peer, in the same run for K = 1000: one window over the whole run with the sparse
//     solve (what slam_refine did before: a dense 3K x 3K system at 10^4 frames would need
//     7 GB); one_window_over_ours = its time over ours.
// Counters: pixel factors, windows, iterations, final cost per factor. Peak memory: run the
// binary under /usr/bin/time -v with --benchmark_filter (docs/refine.md).
#include <chrono>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "monoscope/rng.h"
#include "monoscope/slam_refine.h"

using namespace monoscope;

namespace {

// The solve's inputs: the start (drifted path, perturbed map), the odometry (exact: the true
// poses), the pixel factors.
struct Scene {
  std::vector<TimedPose> drifted;
  std::vector<Pose2> truth;
  std::vector<SlamLandmark> map;
  std::vector<SlamObservation> obs;
  PinholeCamera cam = PinholeCamera::fromFov(640, 480, 1.0);
  CameraMount mount;
};

Scene makeScene(std::size_t K) {
  Scene s;
  Rng rng(42);
  for (std::size_t k = 0; k < K; ++k) {
    const double a = 2.0 * kPi * static_cast<double>(k) / 330.0;
    s.truth.push_back(Pose2(3.0 * std::cos(a), 3.0 * std::sin(a), wrapTwoPi(a)));
  }
  std::vector<Eigen::Vector3d> pts;
  for (int id = 0; id < 600; ++id) {
    const double a = rng.uniform(0.0, 2.0 * kPi), r = rng.uniform(4.5, 7.0);
    pts.emplace_back(r * std::cos(a), r * std::sin(a), rng.uniform(-0.5, 1.5));
    SlamLandmark l;
    l.id = id;
    l.mean = pts.back() + Eigen::Vector3d(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1),
                                          rng.uniform(-0.1, 0.1));
    s.map.push_back(l);
  }
  for (std::size_t k = 0; k < K; ++k)
    for (int id = 0; id < 600; ++id) {
      Eigen::Vector2d uv;
      if (!projectWorldPoint(s.cam, s.mount, s.truth[k], pts[id], &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() >= s.cam.width || uv.y() >= s.cam.height) continue;
      if ((pts[id] - s.mount.centre(s.truth[k])).norm() > 6.0) continue;
      s.obs.push_back({k, id, uv + Eigen::Vector2d(rng.gaussian(0.5), rng.gaussian(0.5))});
    }
  for (std::size_t k = 0; k < K; ++k) {
    Pose2 p = s.truth[0];
    if (k > 0) {
      const Eigen::Vector3d inc = fsrIncrement(s.truth[k - 1], s.truth[k]);
      p = s.drifted.back().pose.compose(inc.x(), inc.y(), inc.z() + 0.02 * kPi / 180.0);
    }
    s.drifted.push_back({0.2 * static_cast<double>(k), p});
  }
  return s;
}

MotionOptions motion() {
  MotionOptions m;
  m.alpha_for = m.alpha_side = m.alpha_rot = 0.05;
  m.alpha_rot_for = 0.02;
  return m;
}

double solveSeconds(const Scene& s, const SlamRefineOptions& o, SlamRefineSummary* out) {
  const auto t0 = std::chrono::steady_clock::now();
  *out = refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), o);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_SlamRefineRevisited(benchmark::State& state) {
  const auto K = static_cast<std::size_t>(state.range(0));
  const Scene s = makeScene(K);
  SlamRefineOptions o;
  o.pixel_sigma_px = 0.5;
  SlamRefineSummary r;
  double ours = 0.0;
  for (auto _ : state) {
    ours = solveSeconds(s, o, &r);
    state.SetIterationTime(ours);
  }
  state.counters["pixel_factors"] = static_cast<double>(r.observations);
  state.counters["windows"] = static_cast<double>(r.windows);
  state.counters["iterations"] = r.iterations;
  state.counters["cost_per_factor"] = r.final_cost / static_cast<double>(r.observations);
  if (K <= 1000) {
    SlamRefineOptions one = o;
    one.max_window_frames = K;
    one.max_sparse_frames = K;
    SlamRefineSummary p;
    const double peer = solveSeconds(s, one, &p);
    state.counters["one_window_s"] = peer;
    state.counters["one_window_over_ours"] = peer / ours;
    state.counters["one_window_cost_per_factor"] =
        p.final_cost / static_cast<double>(p.observations);
  }
}

}  // namespace

BENCHMARK(BM_SlamRefineRevisited)->Arg(1000)->Arg(2000)->Arg(10000)->UseManualTime()
    ->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_MAIN();
