// Monte Carlo localization: the filter's pieces on hand-made particle sets, tracking, global
// localization and kidnapping on the synthetic bearing log, association with clutter, the
// camera (pixel) update and feature association, determinism and snapshot/restore, the CLI.
// The MRCLAM acceptance numbers are in test_localization_mrclam.cpp.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/localization.h"
#include "test_support.h"

using namespace monoscope;

namespace {

ParamSet syntheticParams(int particles = 1000) {
  ParamSet p;
  p.setOrThrow("mcl_particles", static_cast<double>(particles));
  p.setOrThrow("mcl_kld_min_particles", std::min(500.0, static_cast<double>(particles)));
  p.setOrThrow("mcl_bearing_sigma", 0.02);
  test::setSyntheticLogMotionNoise(&p);
  p.setOrThrow("mcl_time_sigma_xy", 0.01);
  p.setOrThrow("mcl_time_sigma_beta", 0.01);
  return p;
}

MclRunSummary runAll(const Dataset& d, const ParamSet& p, bool global) {
  MclLocalizer loc(d, p, global);
  return runLocalization(loc);
}

double deadReckoningRmse(const Dataset& d) {
  // Odometry re-anchored at the first ground-truth pose.
  const Pose2 g0 = *d.frame(0).ground_truth, o0 = d.frame(0).odometry;
  const double rot = g0.beta - o0.beta, c = std::cos(rot), s = std::sin(rot);
  double se = 0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Pose2& o = d.frame(k).odometry;
    const double dx = o.x - o0.x, dy = o.y - o0.y;
    const double x = g0.x + c * dx - s * dy, y = g0.y + s * dx + c * dy;
    const Pose2& g = *d.frame(k).ground_truth;
    se += (x - g.x) * (x - g.x) + (y - g.y) * (y - g.y);
  }
  return std::sqrt(se / static_cast<double>(d.size()));
}

}  // namespace

TEST(MclParams, RegisteredValidAndChecked) {
  ParamSet p;
  EXPECT_EQ(p.integer("mcl_particles"), 2000);
  std::string why;
  EXPECT_TRUE(p.validate(&why)) << why;
  EXPECT_TRUE(MclOptions::fromParams(p).IsValid(&why)) << why;
  ASSERT_TRUE(p.set("mcl_particles", 100, &why));
  EXPECT_FALSE(p.validate(&why));  // mcl_kld_min_particles 500 > 100
  EXPECT_NE(why.find("mcl_kld_min_particles"), std::string::npos) << why;
  EXPECT_FALSE(p.set("mcl_outlier_weight", 1.5, &why));
  EXPECT_NE(why.find("mcl_outlier_weight"), std::string::npos);
  MclOptions o;
  o.mcl_bearing_sigma = -1;
  EXPECT_THROW(MclFilter(o, MotionOptions{}, 1), Error);
}

TEST(MclFilter, SystematicResamplingKeepsExactProportions) {
  MclOptions o;
  o.mcl_particles = 4;
  o.mcl_kld_min_particles = 1;
  o.mcl_resample_threshold = 1.0;  // always resample
  o.mcl_bearing_sigma = 3.0;       // the update below is nearly flat
  o.mcl_outlier_weight = 0.5;
  MclFilter f(o, MotionOptions{}, 3);
  f.initTracking({0, 0, 0});
  auto& s = f.state();
  s.particles = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  s.logw = {std::log(0.375), std::log(0.375), std::log(0.125), std::log(0.125)};
  BearingSensor bs;
  f.updateBearings({{0.0, Eigen::Vector2d(0.5, 1000.0)}}, bs);
  int inj = -1;
  ASSERT_TRUE(f.finishFrame(MclBounds{}, {}, &inj));
  EXPECT_EQ(inj, 0);
  int a = 0, b = 0;
  for (const auto& q : s.particles) (q.x == 0.0 ? a : b)++;
  EXPECT_EQ(a, 3);
  EXPECT_EQ(b, 1);
  for (double w : s.logw) EXPECT_EQ(w, 0.0);
}

TEST(MclFilter, BearingUpdateFavoursTheConsistentPoseAndBetaZeroFacesPlusY) {
  MclOptions o;
  o.mcl_particles = 3;
  o.mcl_kld_min_particles = 1;
  o.mcl_bearing_sigma = 0.05;
  MclFilter f(o, MotionOptions{}, 3);
  f.initTracking({0, 0, 0});
  auto& s = f.state();
  // A landmark straight ahead of a robot at the origin with beta = 0 is on +y.
  s.particles = {{0, 0, 0}, {0, 0, 0.3}, {0.5, 0, 0}};
  s.logw = {0, 0, 0};
  BearingSensor bs;
  const std::vector<double> lik = f.updateBearings({{0.0, Eigen::Vector2d(0.0, 2.0)}}, bs);
  ASSERT_EQ(lik.size(), 1u);
  EXPECT_GT(s.logw[0], s.logw[1]);
  EXPECT_GT(s.logw[0], s.logw[2]);
  EXPECT_EQ(s.logw[0], 0.0);  // normalised: the best is 0
  // Robust: a grossly wrong bearing lowers every particle to about the outlier floor instead
  // of wiping out the set.
  const std::vector<double> before = s.logw;
  f.updateBearings({{2.5, Eigen::Vector2d(0.0, 2.0)}}, bs);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(s.logw[i], before[i], 1e-6);
  EXPECT_GT(f.nEff(), 1.0);
}

TEST(MclFilter, EstimateIsTheWeightedMeanWithCircularHeading) {
  MclOptions o;
  o.mcl_particles = 2;
  o.mcl_kld_min_particles = 1;
  MclFilter f(o, MotionOptions{}, 3);
  f.initTracking({0, 0, 0});
  auto& s = f.state();
  s.particles = {{0, 0, 0.1}, {2, 4, kTwoPi - 0.1}};
  s.logw = {std::log(0.75), std::log(0.25)};
  const MclEstimate e = f.estimate();
  EXPECT_NEAR(e.mean.x, 0.5, 1e-12);
  EXPECT_NEAR(e.mean.y, 1.0, 1e-12);
  EXPECT_NEAR(wrapPi(e.mean.beta), std::atan2(0.5 * std::sin(0.1), std::cos(0.1)), 1e-12);
  EXPECT_NEAR(e.cov(0, 0), 0.75 * 0.25 + 0.25 * 2.25, 1e-12);
  EXPECT_NEAR(f.nEff(), 1.0 / (0.75 * 0.75 + 0.25 * 0.25), 1e-12);
}

TEST(MclSynthetic, TrackingBeatsDeadReckoning) {
  const auto d = makeSyntheticBearingLog({});
  const MclRunSummary s = runAll(*d, syntheticParams(), false);
  const double dr = deadReckoningRmse(*d);
  std::printf("synthetic tracking RMSE %.4f m, dead reckoning %.4f m\n", s.rmse_m, dr);
  EXPECT_LT(s.rmse_m, 0.10);
  EXPECT_GT(dr, 3.0 * s.rmse_m);
  EXPECT_EQ(s.associations, s.associations_correct);
  EXPECT_GT(s.associations, 500);
}

TEST(MclSynthetic, HungarianAssociationRejectsClutter) {
  SyntheticLogOptions so;
  so.clutter = 2;
  const auto d = makeSyntheticBearingLog(so);
  ParamSet p = syntheticParams();
  p.setOrThrow("mcl_association", "hungarian");
  const MclRunSummary s = runAll(*d, p, false);
  EXPECT_LT(s.rmse_m, 0.15);
  ASSERT_GT(s.associations, 500);
  EXPECT_GT(double(s.associations_correct) / double(s.associations), 0.9);
}

TEST(MclSynthetic, GlobalLocalizationLocksOn) {
  const auto d = makeSyntheticBearingLog({});
  ParamSet p = syntheticParams(20000);
  p.setOrThrow("mcl_kld", "true");
  p.setOrThrow("mcl_alpha_slow", 0.01);
  const MclRunSummary s = runAll(*d, p, true);
  const long k = lockOnFrame(s, 0.3, 10.0);
  ASSERT_GE(k, 0);
  std::printf("global: locked on after %.1f s, RMSE after %.4f m\n",
              s.t[static_cast<std::size_t>(k)] - s.t[0], rmseFrom(s, static_cast<std::size_t>(k)));
  EXPECT_LT(s.t[static_cast<std::size_t>(k)] - s.t[0], 60.0);
  EXPECT_LT(rmseFrom(s, static_cast<std::size_t>(k)), 0.15);
}

TEST(MclSynthetic, RecoversFromKidnapping) {
  SyntheticLogOptions so;
  so.duration_s = 180.0;
  so.kidnap_t_s = 60.0;
  const auto d = makeSyntheticBearingLog(so);
  ParamSet p = syntheticParams(3000);
  p.setOrThrow("mcl_alpha_slow", 0.01);
  p.setOrThrow("mcl_alpha_fast", 0.2);
  const MclRunSummary s = runAll(*d, p, false);
  // Before: tracked. Just after: lost (the error is metres). Within 60 s: locked on again.
  std::size_t kid = 0;
  while (s.t[kid] < so.kidnap_t_s) ++kid;
  EXPECT_LT(rmseFrom(s, 0) , 10.0);
  EXPECT_GT(s.error_m[kid], 1.0);
  MclRunSummary after = s;
  after.t.erase(after.t.begin(), after.t.begin() + static_cast<std::ptrdiff_t>(kid));
  after.error_m.erase(after.error_m.begin(), after.error_m.begin() + static_cast<std::ptrdiff_t>(kid));
  const long k = lockOnFrame(after, 0.3, 10.0);
  ASSERT_GE(k, 0);
  std::printf("kidnapped at %.1f s (error %.2f m): locked on again %.1f s later\n",
              so.kidnap_t_s, s.error_m[kid], after.t[static_cast<std::size_t>(k)] - so.kidnap_t_s);
  EXPECT_LT(after.t[static_cast<std::size_t>(k)] - so.kidnap_t_s, 60.0);
  // Without injection it does not recover within the log.
  ParamSet q = syntheticParams(3000);
  const MclRunSummary s2 = runAll(*d, q, false);
  EXPECT_GT(rmseFrom(s2, kid + 600), 0.5);
}

TEST(MclSynthetic, KldShrinksTheParticleSetWhenConverged) {
  const auto d = makeSyntheticBearingLog({});
  ParamSet p = syntheticParams(20000);
  p.setOrThrow("mcl_kld", "true");
  MclLocalizer loc(*d, p, true);
  std::size_t first = 0, last = 0;
  bool seen = false;
  while (!loc.done()) {
    const MclFrameResult r = loc.step();
    if (r.resampled && !seen) {
      first = r.particle_count;
      seen = true;
    }
    last = r.particle_count;
  }
  EXPECT_GT(first, 5000u);  // spread out: many bins
  EXPECT_LT(last, 3000u);   // converged
  EXPECT_GE(last, 500u);    // never below mcl_kld_min_particles
}

TEST(MclDeterminism, SameSeedSameBitsAnyThreadCount) {
  const auto d = makeSyntheticBearingLog({});
  ParamSet p = syntheticParams(5000);  // two chunks
  p.setOrThrow("mcl_threads", 2.0);
  const MclRunSummary a = runAll(*d, p, false);
  const MclRunSummary b = runAll(*d, p, false);
  p.setOrThrow("mcl_threads", 1.0);
  const MclRunSummary c = runAll(*d, p, false);
  p.setOrThrow("seed", 43.0);
  const MclRunSummary e = runAll(*d, p, false);
  ASSERT_EQ(a.estimate.size(), b.estimate.size());
  bool differs = false;
  for (std::size_t k = 0; k < a.estimate.size(); ++k) {
    ASSERT_EQ(a.estimate[k], b.estimate[k]) << k;
    ASSERT_EQ(a.estimate[k], c.estimate[k]) << k;
    differs = differs || a.estimate[k] != e.estimate[k];
  }
  EXPECT_TRUE(differs);
}

TEST(MclDeterminism, SnapshotRestoreReplaysExactly) {
  const auto d = makeSyntheticBearingLog({});
  ParamSet p = syntheticParams(2000);
  p.setOrThrow("mcl_alpha_slow", 0.01);
  MclLocalizer loc(*d, p, false);
  loc.setKeepParticles(true);
  for (int k = 0; k < 100; ++k) loc.step();
  const MclState snap = loc.state();
  std::vector<MclFrameResult> first;
  for (int k = 0; k < 50; ++k) first.push_back(loc.step());
  loc.setState(snap);
  EXPECT_EQ(loc.nextFrame(), 100u);
  for (int k = 0; k < 50; ++k) {
    const MclFrameResult r = loc.step();
    ASSERT_EQ(r.frame, first[static_cast<std::size_t>(k)].frame);
    ASSERT_EQ(r.estimate.mean, first[static_cast<std::size_t>(k)].estimate.mean);
    ASSERT_EQ(r.particles_after, first[static_cast<std::size_t>(k)].particles_after);
    ASSERT_EQ(r.weights_before, first[static_cast<std::size_t>(k)].weights_before);
  }
  const MclFrameResult& r = first.back();
  EXPECT_EQ(r.particles_before.size(), r.weights_before.size());
  EXPECT_EQ(r.particles_after.size(), r.particle_count);
}

TEST(MclCamera, PixelUpdateAndFeatureAssociation) {
  const PinholeCamera cam = PinholeCamera::fromFov(640, 480, 1.0);
  CameraMount mount;
  mount.height_m = 0.3;
  Rng rng(5);
  LandmarkMap map;
  for (int i = 0; i < 30; ++i) {
    Landmark l;
    l.id = i;
    l.position = Eigen::Vector3d(rng.uniform(-3, 3), rng.uniform(2, 8), rng.uniform(0, 2));
    for (int c = 0; c < 64; ++c) l.descriptor.push_back(static_cast<float>(rng.uniform(-1, 1)));
    map.landmarks.push_back(l);
  }
  const Pose2 truth(0.1, 0.2, 0.05);
  MclFeatures z;
  std::vector<int> trueId;
  for (const auto& l : map.landmarks) {
    Eigen::Vector2d uv;
    if (!projectWorldPoint(cam, mount, truth, l.position, &uv) || !cam.inImage(uv)) continue;
    z.uv.push_back(uv + Eigen::Vector2d(rng.gaussian(1.0), rng.gaussian(1.0)));
    cv::Mat row(1, 64, CV_32F);
    for (int c = 0; c < 64; ++c)
      row.at<float>(0, c) = l.descriptor[static_cast<std::size_t>(c)] +
                            static_cast<float>(rng.gaussian(0.05));
    z.descriptors.push_back(row);
    trueId.push_back(l.id);
  }
  ASSERT_GE(z.uv.size(), 8u);
  MclOptions o;
  o.mcl_particles = 2000;
  o.mcl_pixel_sigma = 2.0;
  o.mcl_init_sigma_xy = 0.2;
  o.mcl_init_sigma_beta = 0.05;
  MclFilter f(o, MotionOptions{}, 9);
  f.initTracking(truth);
  const double e0 = std::hypot(f.estimate().mean.x - truth.x, f.estimate().mean.y - truth.y);
  const Eigen::Matrix3d c0 = f.estimate().cov;
  std::vector<MclPair> pairs;
  MatchOptions mo;
  mo.match_w_space = 0.02;
  const std::vector<MclPixel> px = associateFeatures(f, z, map, cam, mount, mo, &pairs);
  ASSERT_EQ(px.size(), pairs.size());
  ASSERT_GE(pairs.size(), z.uv.size() - 1);
  for (const auto& q : pairs)
    EXPECT_EQ(q.landmark_id, trueId[static_cast<std::size_t>(q.observation)]);
  f.updatePixels(px, cam, mount);
  const MclEstimate e1 = f.estimate();
  EXPECT_LT(std::hypot(e1.mean.x - truth.x, e1.mean.y - truth.y), std::max(0.05, e0));
  EXPECT_LT(e1.cov(0, 0) + e1.cov(1, 1), 0.25 * (c0(0, 0) + c0(1, 1)));
}

TEST(MclLocalizer, RejectsLogsWithoutAMap) {
  auto d = makeSyntheticBearingLog({});
  d->landmark_map.reset();
  ParamSet p = syntheticParams();
  try {
    MclLocalizer loc(*d, p, false);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("landmark map"), std::string::npos) << e.what();
  }
}

TEST(MclCli, LocalizeDemoWritesTrajectoryFramesAndParams) {
  const std::string out = test::tempDir("mcl_cli");
  const auto r = test::runCommand(test::cliPath() + " localize --demo --set mcl_particles=800 --out " + out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("position RMSE"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("100%"), std::string::npos);
  const std::string tum = test::readFile(out + "/trajectory.tum");
  const std::string csv = test::readFile(out + "/frames.csv");
  const std::string js = test::readFile(out + "/params.json");
  std::size_t lines = 0;
  for (char c : tum) lines += c == '\n';
  EXPECT_EQ(lines, 601u + 2u);  // 120 s at 5 Hz, plus 2 header lines
  EXPECT_EQ(csv.rfind("frame,t,x,y,beta,n_eff", 0), 0u);
  EXPECT_NE(js.find("\"mcl_particles\": 800"), std::string::npos) << js;
  const auto bad = test::runCommand(test::cliPath() + " localize --demo --set mcl_particles=0 --out " + out);
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("mcl_particles"), std::string::npos) << bad.err;
  const auto usage = test::runCommand(test::cliPath() + " localize --out " + out);
  EXPECT_EQ(usage.exitCode, 2);
}
