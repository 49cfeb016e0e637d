// Helpers shared by the SLAM tests (test_slam.cpp, test_slam_runner.cpp).
#pragma once

#include <cmath>
#include <fstream>
#include <memory>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/evaluation.h"
#include "monoscope/localization.h"
#include "monoscope/session.h"
#include "monoscope/slam.h"
#include "test_support.h"

namespace slam_test {

using namespace monoscope;

// A runSlam callback that looks at every frame and never stops the run (f may use ASSERT_*).
template <class F>
auto eachFrame(F f) {
  return [f](const SlamFrameResult& r) mutable {
    f(r);
    return RunControl::Continue;
  };
}

inline SlamLandmark lm(int id, double x, double y) {
  SlamLandmark l;
  l.id = id;
  l.mean = Eigen::Vector3d(x, y, 0.0);
  return l;
}

// Two particles with the bearing sigma and outlier weight given: the weight tests' options.
inline SlamOptions twoParticles(double bearingSigma, double outlierWeight) {
  SlamOptions o;
  o.slam_particles = 2;
  o.slam_bearing_sigma = bearingSigma;
  o.slam_outlier_weight = outlierWeight;
  return o;
}

// Starts f's two particles at the origin with landmark 7 at (-0.5, 3) of covariance var * I
// in both maps and turns particle 1 by 0.1 rad; returns the landmark.
inline SlamLandmark twoViewsOfSeven(SlamFilter& f, double var) {
  f.init(Pose2(0, 0, 0), 0.0);
  SlamLandmark l = lm(7, -0.5, 3.0);
  l.cov = var * Eigen::Matrix3d::Identity();
  for (std::size_t i = 0; i < 2; ++i) f.state().maps[i].set(l);
  f.state().poses[1].beta += 0.1;
  return l;
}

inline ParamSet demoParams(int particles = 100) {
  ParamSet p;
  p.setOrThrow("slam_particles", static_cast<double>(particles));
  test::setSyntheticLogMotionNoise(&p);
  p.setOrThrow("slam_bearing_sigma", 0.02);
  p.setOrThrow("slam_hyp_max_depth", 10.0);
  p.setOrThrow("slam_time_sigma_xy", 0.005);
  p.setOrThrow("slam_time_sigma_beta", 0.005);
  return p;
}

// The 60 s synthetic log, run with 40 particles and per-particle candidates (plus `islands`).
inline std::unique_ptr<MemoryDataset> shortLog() {
  SyntheticLogOptions so;
  so.duration_s = 60;
  return makeSyntheticBearingLog(so);
}
inline ParamSet perParticleParams(int islands) {
  ParamSet p = demoParams(40);
  p.setOrThrow("slam_candidates", std::string("particle"));
  p.setOrThrow("slam_islands", static_cast<double>(islands));
  return p;
}
// Two runs of d with the same parameters gave the same bits; the first mapped every landmark
// and halved dead reckoning's ATE.
inline void expectRepeatsAndMaps(const Dataset& d, const SlamRunSummary& sa, const SlamRunSummary& sb) {
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k)
    ASSERT_EQ(sa.best_path[k].pose, sb.best_path[k].pose) << k;
  // The smoothed estimate too (its sums never run in address order).
  ASSERT_TRUE(sa.smoothed && sb.smoothed);
  ASSERT_EQ(sa.smoothed->path.size(), sb.smoothed->path.size());
  for (std::size_t k = 0; k < sa.smoothed->path.size(); ++k)
    ASSERT_EQ(sa.smoothed->path[k].pose, sb.smoothed->path[k].pose) << k;
  ASSERT_EQ(sa.smoothed->map.size(), sb.smoothed->map.size());
  for (std::size_t i = 0; i < sa.smoothed->map.size(); ++i) {
    EXPECT_EQ(sa.smoothed->map[i].mean, sb.smoothed->map[i].mean);
    EXPECT_EQ(sa.smoothed->map[i].cov, sb.smoothed->map[i].cov);
  }
  EXPECT_EQ(sa.map.size(), d.landmarks()->size());
  const auto eb = evaluateTrajectory(d.groundTruthTrack(), sa.best_path);
  std::vector<TimedPose> odo = d.odometryTrack();
  const auto eo = evaluateTrajectory(d.groundTruthTrack(), odo);
  EXPECT_LT(eb.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse);
}

// A session seeks to `frame`, on to `beyond` and back; a fresh one seeks to `beyond` and then
// to `frame`, recomputing it from a snapshot. The three results at `frame`.
struct StepBack {
  std::shared_ptr<const FrameResult> first, back, again;
};
inline StepBack stepBack(const Dataset& d, const ParamSet& p, std::size_t frame, std::size_t beyond) {
  SessionOptions opt;
  opt.snapshot_every = 7;
  StepBack r;
  Session s1(std::make_unique<SlamRunner>(d, p), p, opt);
  r.first = s1.seek(frame);
  s1.seek(beyond);
  r.back = s1.seek(frame);
  Session s2(std::make_unique<SlamRunner>(d, p), p, opt);
  s2.seek(beyond);
  r.again = s2.seek(frame);
  return r;
}

inline long residentBytes() {
  std::ifstream f("/proc/self/statm");
  long size = 0, rss = 0;
  f >> size >> rss;
  return rss * sysconf(_SC_PAGESIZE);
}


}  // namespace slam_test
