// Bundle adjustment of a finished camera SLAM run (slam_refine.h): the odometry increment and
// its Jacobians against numerical differences, recovery of a drifted scene from its pixels and
// odometry, the Huber loss against wrong associations, determinism, progress and abort, and the
// errors. The camera loop itself (refined map against the filter's) is in test_slam_camera.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/rng.h"
#include "monoscope/slam_refine.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::test::expectError;

namespace {

// A robot driving a 90-degree arc of radius 3 m among 100 points; every point in its image
// within 6 m is observed with 0.5 px noise. Odometry exact; the path given to refineSlam
// drifts in heading (0.3 degrees a frame) and the landmarks are off by up to 0.2 m.
struct Scene {
  PinholeCamera cam = PinholeCamera::fromFov(640, 480, 1.0);
  CameraMount mount;
  std::vector<Pose2> truth;
  std::vector<TimedPose> drifted;
  std::vector<SlamLandmark> trueMap, map;
  std::vector<SlamObservation> obs;
};

Scene makeScene(std::uint64_t seed, double outlierFraction = 0.0) {
  Scene s;
  Rng rng(seed);
  const int K = 40;
  for (int k = 0; k < K; ++k) {
    const double a = 0.5 * kPi * k / (K - 1);
    // Counter-clockwise round (0, 0) from (3, 0): heading = direction of travel.
    s.truth.push_back(Pose2(3.0 * std::cos(a), 3.0 * std::sin(a), wrapTwoPi(a)));
  }
  // 100 points, each on the ray of a random pixel of a random frame at 2-6 m: seen from there
  // and the frames around it.
  for (int id = 0; id < 100; ++id) {
    const Pose2& p = s.truth[rng.below(static_cast<std::uint64_t>(K))];
    const Eigen::Vector2d px(rng.uniform(50.0, 590.0), rng.uniform(50.0, 430.0));
    const Eigen::Vector3d dir = s.mount.directionToWorld(p, s.cam.unproject(px));
    SlamLandmark l;
    l.id = id;
    l.mean = s.mount.centre(p) + rng.uniform(2.0, 6.0) * dir.normalized();
    s.trueMap.push_back(l);
  }
  for (std::size_t k = 0; k < s.truth.size(); ++k)
    for (const SlamLandmark& l : s.trueMap) {
      Eigen::Vector2d uv;
      if (!projectWorldPoint(s.cam, s.mount, s.truth[k], l.mean, &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() >= s.cam.width || uv.y() >= s.cam.height) continue;
      if ((l.mean - s.mount.centre(s.truth[k])).norm() > 6.5) continue;
      SlamObservation z;
      z.frame = k;
      z.landmark_id = l.id;
      z.uv = uv + Eigen::Vector2d(rng.gaussian(0.5), rng.gaussian(0.5));
      if (rng.uniform() < outlierFraction)
        z.uv = Eigen::Vector2d(rng.uniform(0.0, s.cam.width), rng.uniform(0.0, s.cam.height));
      s.obs.push_back(z);
    }
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    // Drifted path: each increment turned 0.3 degrees more than the truth (the first pose exact).
    Pose2 p = s.truth[0];
    if (k > 0) {
      const Pose2& q = s.drifted.back().pose;
      const Eigen::Vector3d inc = fsrIncrement(s.truth[k - 1], s.truth[k]);
      p = q.compose(inc.x(), inc.y(), inc.z() + 0.3 * kPi / 180.0);
    }
    s.drifted.push_back({0.2 * static_cast<double>(k), p});
  }
  for (const SlamLandmark& l : s.trueMap) {
    SlamLandmark m = l;
    m.mean += Eigen::Vector3d(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1));
    s.map.push_back(m);
  }
  return s;
}

MotionOptions motion() {
  MotionOptions m;
  m.alpha_for = 0.05;
  m.alpha_side = 0.05;
  m.alpha_rot = 0.05;
  m.alpha_rot_for = 0.02;
  return m;
}

SlamRefineOptions options() {
  SlamRefineOptions o;
  o.pixel_sigma_px = 0.5;
  return o;
}

double maxPoseError(const std::vector<TimedPose>& a, const std::vector<Pose2>& b) {
  double e = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
    e = std::max(e, std::hypot(a[k].pose.x - b[k].x, a[k].pose.y - b[k].y));
  return e;
}

double medianLandmarkError(const std::vector<SlamLandmark>& a, const std::vector<SlamLandmark>& b) {
  std::vector<double> e;
  for (std::size_t j = 0; j < a.size(); ++j) e.push_back((a[j].mean - b[j].mean).norm());
  std::sort(e.begin(), e.end());
  return e[e.size() / 2];
}

}  // namespace

TEST(SlamRefine, FsrIncrementRoundTripsAndItsJacobiansMatchNumericalDifferences) {
  Rng rng(42);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose2 a(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 2 * kPi));
    const Pose2 b(a.x + rng.uniform(-0.5, 0.5), a.y + rng.uniform(-0.5, 0.5),
                  wrapTwoPi(a.beta + rng.uniform(-0.5, 0.5)));
    Eigen::Matrix3d Ja, Jb;
    const Eigen::Vector3d inc = fsrIncrement(a, b, &Ja, &Jb);
    const Pose2 back = a.compose(inc.x(), inc.y(), inc.z());
    EXPECT_NEAR(back.x, b.x, 1e-12);
    EXPECT_NEAR(back.y, b.y, 1e-12);
    EXPECT_NEAR(wrapPi(back.beta - b.beta), 0.0, 1e-12);
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      Pose2 ap = a, am = a, bp = b, bm = b;
      double* fa[3] = {&ap.x, &ap.y, &ap.beta};
      double* fam[3] = {&am.x, &am.y, &am.beta};
      double* fb[3] = {&bp.x, &bp.y, &bp.beta};
      double* fbm[3] = {&bm.x, &bm.y, &bm.beta};
      *fa[c] += h;
      *fam[c] -= h;
      *fb[c] += h;
      *fbm[c] -= h;
      Eigen::Vector3d da = (fsrIncrement(ap, b) - fsrIncrement(am, b)) / (2 * h);
      Eigen::Vector3d db = (fsrIncrement(a, bp) - fsrIncrement(a, bm)) / (2 * h);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(Ja(r, c), da(r), 1e-7) << "d inc" << r << " / d a" << c;
        EXPECT_NEAR(Jb(r, c), db(r), 1e-7) << "d inc" << r << " / d b" << c;
      }
    }
  }
}

TEST(SlamRefine, RecoversADriftedPathAndMapFromPixelsAndOdometry) {
  const Scene s = makeScene(42);
  ASSERT_GT(s.obs.size(), 1000u);
  const double pathBefore = maxPoseError(s.drifted, s.truth);
  const double mapBefore = medianLandmarkError(s.map, s.trueMap);
  EXPECT_GT(pathBefore, 0.3);  // 12 degrees of heading drift at the end
  std::vector<Pose2> odo = s.truth;
  const SlamRefineSummary r =
      refineSlam(s.drifted, odo, s.map, s.obs, s.cam, s.mount, motion(), options());
  const double pathAfter = maxPoseError(r.path, s.truth);
  const double mapAfter = medianLandmarkError(r.map, s.trueMap);
  std::printf("refine: path error %.4f -> %.4f m, landmark median %.4f -> %.4f m, cost %.1f -> "
              "%.1f in %d iterations (%s)\n",
              pathBefore, pathAfter, mapBefore, mapAfter, r.initial_cost, r.final_cost,
              r.iterations, r.termination.c_str());
  EXPECT_LT(pathAfter, 0.015);
  EXPECT_LT(mapAfter, 0.03);
  // The minimum it reaches is the one a start at the truth reaches (the noise's, not the drift's).
  std::vector<TimedPose> truePath = s.drifted;
  for (std::size_t k = 0; k < truePath.size(); ++k) truePath[k].pose = s.truth[k];
  const SlamRefineSummary t =
      refineSlam(truePath, odo, s.trueMap, s.obs, s.cam, s.mount, motion(), options());
  std::vector<Pose2> tp;
  for (const auto& q : t.path) tp.push_back(q.pose);
  EXPECT_LT(maxPoseError(r.path, tp), 1e-3);
  EXPECT_LT(medianLandmarkError(r.map, t.map), 1e-3);
  EXPECT_NEAR(r.final_cost, t.final_cost, 1e-3 * t.final_cost);
  EXPECT_LT(r.final_cost, 0.01 * r.initial_cost);
  EXPECT_EQ(r.termination, "converged");
  EXPECT_EQ(r.landmarks_refined, s.map.size());
  EXPECT_EQ(r.observations, s.obs.size());
  // ~1 per factor at the truth: the cost is a chi-square / 2 of ~2 dof per pixel factor.
  EXPECT_LT(r.final_cost, 1.5 * static_cast<double>(r.observations));
  ASSERT_EQ(r.path.size(), s.drifted.size());
  for (std::size_t k = 0; k < r.path.size(); ++k) EXPECT_EQ(r.path[k].t, s.drifted[k].t);
  EXPECT_EQ(r.path[0].pose, s.drifted[0].pose);  // the first pose is held
  // Each refined landmark's covariance is a 3x3 SPD matrix that shrinks with its rays.
  for (const SlamLandmark& l : r.map) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(l.cov);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    EXPECT_LT(es.eigenvalues().maxCoeff(), 0.5);
  }
}

TEST(SlamRefine, WindowsAndTheDenseSolveReachTheWholeSolvesResult) {
  const Scene s = makeScene(42);
  const SlamRefineSummary whole =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), options());
  EXPECT_EQ(whole.windows, 1u);
  // The same system factored densely: the same minimum up to rounding.
  SlamRefineOptions dense = options();
  dense.max_sparse_frames = 0;
  const SlamRefineSummary d =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), dense);
  EXPECT_EQ(d.termination, "converged");
  std::vector<Pose2> wp;
  for (const auto& q : whole.path) wp.push_back(q.pose);
  EXPECT_LT(maxPoseError(d.path, wp), 1e-6);
  EXPECT_NEAR(d.final_cost, whole.final_cost, 1e-6 * whole.final_cost);
  // Windows of 16 frames over the 40 (1-16, 13-28, 25-39): every frame refined, near the truth.
  SlamRefineOptions win = options();
  win.max_window_frames = 16;
  std::vector<SlamRefineIteration> its;
  const SlamRefineSummary w =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), win,
                 [&](const SlamRefineIteration& it) {
                   its.push_back(it);
                   return true;
                 });
  EXPECT_EQ(w.windows, 3u);
  ASSERT_FALSE(its.empty());
  EXPECT_EQ(its.front().window, 0u);
  EXPECT_EQ(its.front().first_frame, 1u);
  EXPECT_EQ(its.front().end_frame, 17u);
  EXPECT_EQ(its.back().window, 2u);
  EXPECT_EQ(its.back().windows, 3u);
  EXPECT_EQ(its.back().end_frame, s.drifted.size());
  EXPECT_EQ(static_cast<int>(its.size()), w.iterations);
  std::printf("windows: path error %.4f m (whole %.4f m), cost %.1f (whole %.1f)\n",
              maxPoseError(w.path, s.truth), maxPoseError(whole.path, s.truth), w.final_cost,
              whole.final_cost);
  EXPECT_LT(maxPoseError(w.path, s.truth), 0.015);
  EXPECT_LT(medianLandmarkError(w.map, s.trueMap), 0.03);
  EXPECT_LT(w.final_cost, 1.01 * whole.final_cost);
  EXPECT_EQ(w.windows_carried, 2u);
  // Stopped in the second window: the third is not solved, its frames keep the filter's poses
  // moved rigidly by the corrections of the windows before (the same steps from frame to frame).
  const SlamRefineSummary a =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), win,
                 [](const SlamRefineIteration& it) { return it.window < 1; });
  EXPECT_EQ(a.termination, "aborted");
  for (std::size_t k = 29; k < s.drifted.size(); ++k) {
    const Eigen::Vector3d dd = fsrIncrement(a.path[k - 1].pose, a.path[k].pose) -
                              fsrIncrement(s.drifted[k - 1].pose, s.drifted[k].pose);
    EXPECT_LT(dd.norm(), 1e-9) << "frame " << k;
  }
  EXPECT_GT(maxPoseError(a.path, s.truth), 0.015);  // the drift of the unsolved frames remains
  EXPECT_NE(a.path[10].pose, s.drifted[10].pose);
}

TEST(SlamRefine, HuberLossKeepsWrongAssociationsFromBendingTheMap) {
  const Scene s = makeScene(7, 0.05);
  const SlamRefineSummary r =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), options());
  EXPECT_LT(maxPoseError(r.path, s.truth), 0.02);
  EXPECT_LT(medianLandmarkError(r.map, s.trueMap), 0.03);
  // About 5% of the factors are uniform pixels: nearly all of them beyond the threshold.
  EXPECT_GT(r.outliers, static_cast<std::size_t>(0.03 * s.obs.size()));
  EXPECT_LT(r.outliers, static_cast<std::size_t>(0.08 * s.obs.size()));
  // Without the Huber loss (threshold huge) the same data bend the map more.
  SlamRefineOptions quad = options();
  quad.huber_k = 1e6;
  const SlamRefineSummary q =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), quad);
  EXPECT_GT(medianLandmarkError(q.map, s.trueMap), 2.0 * medianLandmarkError(r.map, s.trueMap));
}

TEST(SlamRefine, DeterministicAbortableAndLandmarksWithOneRayStay) {
  Scene s = makeScene(3);
  // Landmark 0 keeps a single observation: it must come back unchanged.
  std::vector<SlamObservation> obs;
  bool kept = false;
  for (const auto& z : s.obs) {
    if (z.landmark_id == 0) {
      if (kept) continue;
      kept = true;
    }
    obs.push_back(z);
  }
  ASSERT_TRUE(kept);
  const auto a = refineSlam(s.drifted, s.truth, s.map, obs, s.cam, s.mount, motion(), options());
  const auto b = refineSlam(s.drifted, s.truth, s.map, obs, s.cam, s.mount, motion(), options());
  ASSERT_EQ(a.path.size(), b.path.size());
  for (std::size_t k = 0; k < a.path.size(); ++k) EXPECT_EQ(a.path[k].pose, b.path[k].pose);
  for (std::size_t j = 0; j < a.map.size(); ++j) EXPECT_EQ(a.map[j].mean, b.map[j].mean);
  EXPECT_EQ(a.final_cost, b.final_cost);
  EXPECT_EQ(a.map[0].mean, s.map[0].mean);
  EXPECT_EQ(a.landmarks_refined, s.map.size() - 1);

  int calls = 0;
  const auto c = refineSlam(s.drifted, s.truth, s.map, obs, s.cam, s.mount, motion(), options(),
                            [&](const LmIteration& it) {
                              ++calls;
                              EXPECT_EQ(it.iteration, 1);
                              EXPECT_TRUE(std::isfinite(it.cost));
                              EXPECT_TRUE(it.step_kept);
                              return false;
                            });
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(c.termination, "aborted");
  EXPECT_EQ(c.iterations, 1);
  EXPECT_LT(c.final_cost, c.initial_cost);  // the first step is kept
}

TEST(SlamRefine, BadInputIsRefusedWithTheRule) {
  const Scene s = makeScene(5);
  SlamRefineOptions o = options();
  o.pixel_sigma_px = 0.0;
  expectError([&] { refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), o); },
              "pixel_sigma_px must be a finite number > 0");
  o = options();
  o.min_observations = 1;
  expectError([&] { refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), o); },
              "min_observations must be >= 2");
  o = options();
  o.max_window_frames = 4;
  expectError([&] { refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), o); },
              "max_window_frames must be >= 8");
  std::vector<Pose2> shortOdo(s.truth.begin(), s.truth.end() - 1);
  expectError(
      [&] { refineSlam(s.drifted, shortOdo, s.map, s.obs, s.cam, s.mount, motion(), options()); },
      "40 path poses but 39 odometry poses");
  std::vector<SlamObservation> bad = s.obs;
  bad.push_back({40, 3, Eigen::Vector2d(1, 1)});
  expectError([&] { refineSlam(s.drifted, s.truth, s.map, bad, s.cam, s.mount, motion(), options()); },
              "observation of landmark 3 names frame 40 of a 40-frame path");
  // A NaN pixel is ignored, not propagated.
  bad = s.obs;
  bad.push_back({2, 3, Eigen::Vector2d(std::nan(""), 1)});
  const auto r = refineSlam(s.drifted, s.truth, s.map, bad, s.cam, s.mount, motion(), options());
  EXPECT_EQ(r.observations, s.obs.size());
  for (const auto& l : r.map) EXPECT_TRUE(l.mean.allFinite());
}

namespace {

// A camera driving round a circle of radius 3 m (330 frames a lap, as the simulator's camera
// loop) among 600 points at 4.5-7 m from the centre; every point in view within 6 m observed
// with 0.5 px noise. Odometry exact; the start drifts in heading by driftDeg a frame.
Scene makeLoopScene(std::size_t K, double driftDeg) {
  Scene s;
  Rng rng(42);
  for (std::size_t k = 0; k < K; ++k) {
    const double a = 2.0 * kPi * static_cast<double>(k) / 330.0;
    s.truth.push_back(Pose2(3.0 * std::cos(a), 3.0 * std::sin(a), wrapTwoPi(a)));
  }
  for (int id = 0; id < 600; ++id) {
    const double a = rng.uniform(0.0, 2.0 * kPi), r = rng.uniform(4.5, 7.0);
    SlamLandmark l;
    l.id = id;
    l.mean = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), rng.uniform(-0.5, 1.5));
    s.trueMap.push_back(l);
    l.mean += Eigen::Vector3d(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
    s.map.push_back(l);
  }
  for (std::size_t k = 0; k < K; ++k)
    for (const SlamLandmark& l : s.trueMap) {
      Eigen::Vector2d uv;
      if (!projectWorldPoint(s.cam, s.mount, s.truth[k], l.mean, &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() >= s.cam.width || uv.y() >= s.cam.height) continue;
      if ((l.mean - s.mount.centre(s.truth[k])).norm() > 6.0) continue;
      s.obs.push_back({k, l.id, uv + Eigen::Vector2d(rng.gaussian(0.5), rng.gaussian(0.5))});
    }
  for (std::size_t k = 0; k < K; ++k) {
    Pose2 p = s.truth[0];
    if (k > 0) {
      const Eigen::Vector3d inc = fsrIncrement(s.truth[k - 1], s.truth[k]);
      p = s.drifted.back().pose.compose(inc.x(), inc.y(), inc.z() + driftDeg * kPi / 180.0);
    }
    s.drifted.push_back({0.2 * static_cast<double>(k), p});
  }
  return s;
}

double rmsPoseError(const std::vector<TimedPose>& a, const std::vector<Pose2>& b) {
  double e = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
    e += std::pow(a[k].pose.x - b[k].x, 2) + std::pow(a[k].pose.y - b[k].y, 2);
  return std::sqrt(e / static_cast<double>(a.size()));
}

}  // namespace

TEST(SlamRefine, WindowsCarryTheirCorrectionOntoTheFramesAfterThem) {
  // 400 frames (a lap and a fifth) drifted 0.05 degrees a frame (20 degrees, 1.4 m at the
  // end); windows of 180 frames: 1-180, 136-315, 271-399. Without carrying a window's
  // correction onto the frames after it, the next window starts with a jump at its first
  // unrefined frame (at 600 frames in windows of 250: RMS 0.033 m against the whole solve's
  // 0.004 m, cost 13 x the whole solve's).
  const Scene s = makeLoopScene(400, 0.05);
  SlamRefineOptions o = options();
  const SlamRefineSummary whole =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), o);
  o.max_window_frames = 180;
  const SlamRefineSummary w =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), o);
  std::printf("carry: start RMS %.4f m, whole %.4f m (cost %.1f), windows %.4f m (cost %.1f, %zu "
              "of %zu carried, %s)\n",
              rmsPoseError(s.drifted, s.truth), rmsPoseError(whole.path, s.truth), whole.final_cost,
              rmsPoseError(w.path, s.truth), w.final_cost, w.windows_carried, w.windows,
              w.termination.c_str());
  EXPECT_EQ(whole.windows, 1u);
  EXPECT_EQ(whole.windows_carried, 0u);
  EXPECT_EQ(w.windows, 3u);
  EXPECT_EQ(w.windows_carried, 2u);
  EXPECT_TRUE(w.note.empty());
  EXPECT_GT(rmsPoseError(s.drifted, s.truth), 0.5);
  EXPECT_LT(maxPoseError(w.path, s.truth), 0.015);
  EXPECT_LT(medianLandmarkError(w.map, s.trueMap), 0.03);
  EXPECT_LT(w.final_cost, 1.01 * whole.final_cost);
}

TEST(SlamRefine, AnEstimateTheObjectiveRatesWorseIsNotHandedBack) {
  // Started at the whole solve's minimum, windows of one Levenberg-Marquardt step each leave
  // out the later frames' factors and cannot make up for them: the objective rises, and the
  // start comes back unchanged with a note.
  const Scene s = makeScene(42);
  const SlamRefineSummary whole =
      refineSlam(s.drifted, s.truth, s.map, s.obs, s.cam, s.mount, motion(), options());
  SlamRefineOptions o = options();
  o.max_window_frames = 8;
  o.max_iterations = 1;
  const SlamRefineSummary w =
      refineSlam(whole.path, s.truth, whole.map, s.obs, s.cam, s.mount, motion(), o);
  std::printf("guard: %s\n", w.note.c_str());
  EXPECT_NE(w.note.find("kept the filter's estimate: the refinement raised the objective"),
            std::string::npos);
  EXPECT_EQ(w.final_cost, w.initial_cost);
  ASSERT_EQ(w.path.size(), whole.path.size());
  for (std::size_t k = 0; k < w.path.size(); ++k) EXPECT_EQ(w.path[k].pose, whole.path[k].pose);
  for (std::size_t j = 0; j < w.map.size(); ++j) EXPECT_EQ(w.map[j].mean, whole.map[j].mean);
  // The default windows from a start away from the minimum leave no note.
  EXPECT_TRUE(whole.note.empty());
}
