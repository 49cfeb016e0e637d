// FastSLAM's parts: the copy-on-write map, the shared path tree, Davison's candidate
// initialization on exact data, the weights, islands, resampling, smoothing, memory at 100
// particles x 10^4 landmarks and the parameter rules. The runner and the CLI are in
// test_slam_runner.cpp, the MRCLAM numbers in test_slam_mrclam.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/localization.h"
#include "monoscope/session.h"
#include "monoscope/slam.h"
#include "monoscope/slam_evaluation.h"
#include "test_support.h"
#include "slam_test_support.h"

using namespace monoscope;


using namespace slam_test;

TEST(SlamMap, SetFindReplaceAndOrder) {
  SlamMap m;
  EXPECT_EQ(m.find(3), nullptr);
  for (int id : {7, 0, 300, 15, 16, 4095, 4096})
    m.set(lm(id, id * 1.0, -id * 1.0));
  EXPECT_EQ(m.size(), 7u);
  ASSERT_NE(m.find(300), nullptr);
  EXPECT_EQ(m.find(300)->mean.x(), 300.0);
  EXPECT_EQ(m.find(1), nullptr);
  EXPECT_EQ(m.find(-1), nullptr);
  EXPECT_EQ(m.find(100000), nullptr);
  m.set(lm(300, 1.5, 2.5));  // replace
  EXPECT_EQ(m.size(), 7u);
  EXPECT_EQ(m.find(300)->mean.x(), 1.5);
  std::vector<int> ids;
  m.forEach([&](const SlamLandmark& l) { ids.push_back(l.id); });
  EXPECT_EQ(ids, (std::vector<int>{0, 7, 15, 16, 300, 4095, 4096}));
  EXPECT_THROW(m.set(lm(-2, 0, 0)), Error);
}

TEST(SlamMap, CopyOnWriteSharesUntouchedNodes) {
  SlamMap a;
  for (int id = 0; id < 10000; ++id) a.set(lm(id, id, 0));
  EXPECT_EQ(a.depth(), 4);  // 16^4 = 65536 >= 10^4
  SlamMap b = a;            // one pointer
  EXPECT_EQ(a.root(), b.root());
  b.set(lm(5000, -1, -1));
  EXPECT_EQ(a.find(5000)->mean.x(), 5000.0);  // the original is unchanged
  EXPECT_EQ(b.find(5000)->mean.x(), -1.0);
  EXPECT_NE(a.root(), b.root());
  // Only the root-to-leaf path of id 5000 was copied: the other subtrees are the same nodes.
  int shared = 0;
  for (int i = 0; i < SlamMap::kFan; ++i)
    if (a.root()->child[static_cast<std::size_t>(i)] == b.root()->child[static_cast<std::size_t>(i)])
      ++shared;
  EXPECT_EQ(shared, SlamMap::kFan - 1);
  EXPECT_EQ(a.find(17), b.find(17));  // the same leaf object
  const SlamMap c = a.deepCopy();
  EXPECT_EQ(c.size(), a.size());
  EXPECT_NE(c.find(17), a.find(17));
  EXPECT_EQ(c.find(17)->mean, a.find(17)->mean);
}

TEST(SlamPath, SharedTreeAndLongChainRelease) {
  SlamPath root = std::make_shared<const SlamPathNode>(0.0, Pose2(0, 0, 0), nullptr);
  SlamPath a = std::make_shared<const SlamPathNode>(1.0, Pose2(1, 0, 0), root);
  SlamPath b = std::make_shared<const SlamPathNode>(1.0, Pose2(0, 1, 0), root);
  const auto pa = slamPathPoses(a), pb = slamPathPoses(b);
  ASSERT_EQ(pa.size(), 2u);
  EXPECT_EQ(pa[0].t, 0.0);
  EXPECT_EQ(pa[1].pose.x, 1.0);
  EXPECT_EQ(pb[1].pose.y, 1.0);
  // Two million frames of unshared history: released without recursion (no stack overflow).
  SlamPath chain;
  for (int i = 0; i < 2000000; ++i)
    chain = std::make_shared<const SlamPathNode>(i, Pose2(i, 0, 0), std::move(chain));
  EXPECT_EQ(chain->pose.x, 1999999.0);
  chain.reset();
  SUCCEED();
}

TEST(SlamParams, RegisteredAndChecked) {
  ParamSet p;
  EXPECT_EQ(p.integer("slam_hyp_count"), 100);
  EXPECT_EQ(p.real("slam_hyp_min_depth"), 0.5);
  EXPECT_EQ(p.real("slam_hyp_max_depth"), 5.0);
  EXPECT_EQ(p.real("slam_init_ratio"), 0.3);
  EXPECT_EQ(p.integer("slam_init_min_hyps"), 20);
  EXPECT_EQ(p.integer("slam_cand_max_frames"), 10);
  std::string why;
  EXPECT_TRUE(p.validate(&why)) << why;
  ASSERT_TRUE(p.set("slam_hyp_min_depth", 6.0, &why));
  EXPECT_FALSE(p.validate(&why));
  EXPECT_NE(why.find("slam_hyp_min_depth"), std::string::npos) << why;
  SlamOptions o;
  o.slam_init_min_hyps = 200;  // > slam_hyp_count
  EXPECT_THROW(SlamFilter(o, MotionOptions{}, 1), Error);
  SlamOptions q;
  q.slam_particles = 3;
  q.slam_islands = 4;
  EXPECT_FALSE(q.IsValid(&why));
  EXPECT_NE(why.find("slam_islands"), std::string::npos) << why;
}

// Exact motion and bearings: a robot driving past a landmark sideways. The candidate's
// histogram narrows around the true depth, converges, and the landmark lands near the truth.
TEST(SlamCandidate, HistogramConvergesToTheTrueDepth) {
  SlamOptions o;
  o.slam_particles = 10;
  o.slam_bearing_sigma = 0.005;
  MotionOptions m;
  m.alpha_for = m.alpha_side = m.alpha_rot = m.alpha_rot_for = 0.0;
  SlamFilter f(o, m, 5);
  const BearingSensor s;
  const Eigen::Vector2d L(-0.5, 3.0);  // ahead (+y), slightly left
  Pose2 odom(0, 0, 0);
  f.init(odom, 0.0);
  f.recordPaths(0.0);
  std::vector<int> conv;
  auto pairs = f.observe({{s.bearing(odom, L), 4}}, s, &conv);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].kind, SlamPair::NewCandidate);
  ASSERT_EQ(f.state().candidates.size(), 1u);
  {
    const SlamCandidate& c = f.state().candidates[0];
    EXPECT_EQ(c.depth_m.size(), 100u);
    EXPECT_DOUBLE_EQ(c.depth_m.front(), 0.5);
    EXPECT_DOUBLE_EQ(c.depth_m.back(), 5.0);
    // Every hypothesis lies on the ray: its bearing from the pose is the measured one.
    const Eigen::Vector2d u(std::cos(c.direction_rad), std::sin(c.direction_rad));
    for (double d : {0.5, 2.0, 5.0})
      EXPECT_NEAR(s.bearing(odom, c.origin + d * u), s.bearing(odom, L), 1e-12);
  }
  int frames = 0;
  while (conv.empty() && frames < 9) {
    const Pose2 next = odom.compose(0.05, 0.0, 0.0);  // 5 cm sideways (+x)
    f.predict(odom, next, 0.1);
    odom = next;
    f.observe({{s.bearing(odom, L), 4}}, s, &conv);
    ++frames;
    if (!f.state().candidates.empty()) {
      const SlamCandidate& c = f.state().candidates[0];
      int alive = 0;
      for (auto pr : c.pruned) alive += pr ? 0 : 1;
      EXPECT_EQ(alive, c.alive);
    }
  }
  ASSERT_EQ(conv, std::vector<int>{4}) << "no convergence in " << frames << " frames";
  EXPECT_TRUE(f.state().candidates.empty());
  for (std::size_t i = 0; i < f.size(); ++i) {
    const SlamLandmark* l = f.state().maps[i].find(4);
    ASSERT_NE(l, nullptr);
    // At conversion sigma_depth / mean_depth < 0.3: the mean is within ~1 sigma (0.9 m at 3 m).
    EXPECT_LT((l->mean.head<2>() - L).norm(), 0.6);
    EXPECT_LT((l->mean.head<2>() - L).norm(), std::sqrt(l->cov.trace()));
    EXPECT_GT(l->cov(0, 0), 0.0);
  }
  // The next observation is a landmark update that shrinks the covariance.
  const double before = f.state().maps[0].find(4)->cov.trace();
  pairs = f.observe({{s.bearing(odom.compose(0.05, 0, 0), L), 4}}, s, &conv);
  EXPECT_EQ(pairs[0].kind, SlamPair::Landmark);
  EXPECT_LT(f.state().maps[0].find(4)->cov.trace(), before);
}

// A landmark far beyond slam_hyp_max_depth seen while driving sideways: the near hypotheses
// are pruned, the far ones stay alike, and the histogram is a flat tail up to the range's end.
// By the ratio alone it converges at a depth the range's end sets; slam_init_bounded refuses it.
TEST(SlamCandidate, BoundedInitRefusesAHistogramOpenToTheFarEnd) {
  for (bool bounded : {false, true}) {
    SlamOptions o;
    o.slam_particles = 4;
    o.slam_bearing_sigma = 0.005;
    o.slam_hyp_max_depth = 10.0;
    o.slam_cand_max_frames = 40;
    o.slam_init_bounded = bounded;
    MotionOptions m;
    m.alpha_for = m.alpha_side = m.alpha_rot = m.alpha_rot_for = 0.0;
    SlamFilter f(o, m, 5);
    const BearingSensor s;
    const Eigen::Vector2d L(0.0, 60.0);  // 60 m ahead
    Pose2 odom(0, 0, 0);
    f.init(odom, 0.0);
    std::vector<int> conv;
    f.observe({{s.bearing(odom, L), 3}}, s, &conv);
    for (int k = 0; k < 30 && conv.empty(); ++k) {
      const Pose2 next = odom.compose(0.05, 0.0, 0.0);
      f.predict(odom, next, 0.1);
      odom = next;
      f.observe({{s.bearing(odom, L), 3}}, s, &conv);
    }
    if (!bounded) {
      ASSERT_EQ(conv, std::vector<int>{3});
      const SlamLandmark* l = f.state().maps[0].find(3);
      ASSERT_NE(l, nullptr);
      EXPECT_LT(l->mean.y(), 10.0);  // placed inside the range, far short of 60 m
    } else {
      EXPECT_TRUE(conv.empty());
      ASSERT_EQ(f.state().candidates.size(), 1u);
      const SlamCandidate& c = f.state().candidates[0];
      EXPECT_FALSE(c.pruned.back());  // still open towards the far end
      EXPECT_TRUE(c.pruned.front());  // the near hypotheses are ruled out
      EXPECT_LT(c.sigma_depth_m / c.mean_depth_m, o.slam_init_ratio);  // the ratio alone passes
    }
  }
}

TEST(SlamCandidate, DroppedWithoutParallax) {
  SlamOptions o;
  o.slam_particles = 4;
  MotionOptions m;
  m.alpha_for = m.alpha_side = m.alpha_rot = m.alpha_rot_for = 0.0;
  SlamFilter f(o, m, 5);
  const BearingSensor s;
  f.init(Pose2(0, 0, 0), 0.0);
  std::vector<int> conv;
  for (int k = 0; k < 10; ++k) {
    f.observe({{0.1, 2}}, s, &conv);  // the robot never moves: no depth information
    EXPECT_EQ(f.state().candidates.size(), 1u) << k;
  }
  // Creation + 9 updates kept it; the 10th update drops it.
  f.observe({{0.1, 2}}, s, &conv);
  EXPECT_TRUE(f.state().candidates.empty());
  EXPECT_TRUE(conv.empty());
  EXPECT_EQ(f.state().maps[0].size(), 0u);
  f.observe({{0.1, 2}}, s, &conv);  // a new sighting starts a new candidate
  EXPECT_EQ(f.state().candidates.size(), 1u);
}

// slam_candidates = particle: each particle starts its own histogram along its own ray, and a
// later sighting weighs the particle by the histogram's predictive likelihood. Two particles at
// the same place, the second's heading 0.1 rad off after the first sighting (as a wrong turn of
// the odometry would leave it): seen again without moving, the first predicts the bearing
// exactly at every depth and the second 0.1 rad off, so its weight falls by about
// exp(-0.5 (0.1 / sigma)^2) (plus the outlier term). With shared candidates both weigh the same.
TEST(SlamCandidate, PerParticleCandidatesWeighTheParticles) {
  for (const char* mode : {"particle", "shared"}) {
    SlamOptions o = twoParticles(0.05, 0.01);
    o.slam_candidates = mode;
    SlamFilter f(o, MotionOptions{}, 5);
    const BearingSensor s;
    f.init(Pose2(0, 0, 0), 0.0);
    std::vector<int> conv;
    auto pairs = f.observe({{0.3, 7}}, s, &conv);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_EQ(pairs[0].kind, SlamPair::NewCandidate);
    const bool perParticle = std::string(mode) == "particle";
    EXPECT_EQ(f.state().particle_candidates.size(), perParticle ? 2u : 0u);
    EXPECT_EQ(f.state().candidates.size(), perParticle ? 0u : 1u);
    EXPECT_EQ(f.candidatesOf(0).size(), 1u);
    f.state().poses[1].beta += 0.1;
    pairs = f.observe({{0.3, 7}}, s, &conv);
    EXPECT_EQ(pairs[0].kind, SlamPair::Candidate);
    const auto w = f.normalizedWeights();
    if (perParticle) {
      const double g = std::exp(-0.5 * 4.0), uniform = 0.01 / (2.0 * s.fov_half_rad);
      const double norm = 1.0 / std::sqrt(2.0 * kPi * 0.05 * 0.05);
      const double expected = (0.99 * norm * g + uniform) / (0.99 * norm + uniform);
      EXPECT_NEAR(w[1] / w[0], expected, 1e-3 * expected);
      // Each particle's histogram is its own: the second one's points are off the first's ray.
      const SlamCandidate c0 = f.candidatesOf(0)[0], c1 = f.candidatesOf(1)[0];
      EXPECT_EQ(c0.frames, 1);
      EXPECT_EQ(c0.direction_rad, c1.direction_rad);  // made before the heading changed
      EXPECT_GT(c0.alive, 0);
    } else {
      EXPECT_EQ(w[0], w[1]);
    }
  }
  SlamOptions bad;
  bad.slam_candidates = "particle";
  bad.slam_association = "hungarian";
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("slam_candidates"), std::string::npos) << why;
}

// slam_hyp_prior = log: each hypothesis counts with its cell's width over its depth. The
// candidate's statistics use those masses, and the predictive likelihood no longer favours a
// larger map. Two particles see the same two bearings of one point; the second one moved twice
// as far in between, so its world is the first's scaled by 2 (the point at 6 m instead of 3 m).
// With a prior uniform in depth it is weighed ~2x the first; uniform in log depth, ~1x.
TEST(SlamCandidate, LogPriorWeighsAScaledMapTheSame) {
  for (const char* prior : {"depth", "log"}) {
    SlamOptions o = twoParticles(0.01, 0.0);
    o.slam_candidates = "particle";
    o.slam_hyp_prior = prior;
    o.slam_hyp_count = 2000;
    o.slam_hyp_min_depth = 0.5;
    o.slam_hyp_max_depth = 20.0;
    o.slam_init_ratio = 1e-4;  // stays a candidate
    SlamFilter f(o, MotionOptions{}, 5);
    const BearingSensor s;
    const Pose2 start(0, 0, 0);
    f.init(start, 0.0);
    const Eigen::Vector2d L(-0.5, 3.0);
    std::vector<int> conv;
    f.observe({{s.bearing(start, L), 7}}, s, &conv);
    {
      // The statistics use the masses: flat weights give the prior's mean.
      const SlamCandidate c = f.candidatesOf(0)[0];
      const std::size_t H = c.depth_m.size();
      double sw = 0, sd = 0;
      for (std::size_t k = 0; k < H; ++k) {
        const double lo = c.depth_m[k == 0 ? 0 : k - 1], hi = c.depth_m[k + 1 == H ? k : k + 1];
        const double m = std::string(prior) == "log" ? (hi - lo) / c.depth_m[k] : 1.0;
        sw += m;
        sd += m * c.depth_m[k];
      }
      EXPECT_NEAR(c.mean_depth_m, sd / sw, 1e-9);
      if (std::string(prior) == "log") {
        EXPECT_LT(c.mean_depth_m, 0.5 * (0.5 + 20.0) - 3.0);
      }
    }
    f.state().poses[0] = start.compose(0.3, 0.0, 0.0);
    f.state().poses[1] = start.compose(0.6, 0.0, 0.0);
    f.observe({{s.bearing(f.state().poses[0], L), 7}}, s, &conv);
    ASSERT_TRUE(conv.empty());
    const auto w = f.normalizedWeights();
    std::printf("%s prior: weight ratio %.4f\n", prior, w[1] / w[0]);
    if (std::string(prior) == "log")
      EXPECT_NEAR(w[1] / w[0], 1.0, 0.01) << prior;
    else
      EXPECT_NEAR(w[1] / w[0], 2.0, 0.01) << prior;
  }
}

// slam_weight_bearing_sigma: the weights use it, the landmark EKF keeps slam_bearing_sigma.
TEST(SlamFilter, WeightBearingSigmaWeighsWithoutChangingTheEkf) {
  std::vector<Eigen::Vector3d> means;
  for (double ws : {0.0, 0.08}) {
    SlamOptions o = twoParticles(0.05, 0.01);
    o.slam_weight_bearing_sigma = ws;
    SlamFilter f(o, MotionOptions{}, 5);
    const BearingSensor s;
    const SlamLandmark l = twoViewsOfSeven(f, 1e-10);
    const double z = s.bearing(f.state().poses[0], l.mean.head<2>());
    std::vector<int> conv;
    auto pairs = f.observe({{z, 7}}, s, &conv);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_EQ(pairs[0].kind, SlamPair::Landmark);
    const double sw = ws > 0.0 ? ws : 0.05;
    const double norm = 1.0 / std::sqrt(2.0 * kPi * sw * sw);
    const double uniform = 0.01 / (2.0 * s.fov_half_rad);
    const double expected = (0.99 * norm * std::exp(-0.5 * 0.01 / (sw * sw)) + uniform) /
                            (0.99 * norm + uniform);
    const auto w = f.normalizedWeights();
    EXPECT_NEAR(w[1] / w[0], expected, 1e-4 * expected) << ws;
    for (std::size_t i = 0; i < 2; ++i) means.push_back(f.state().maps[i].find(7)->mean);
  }
  // The EKF updates are the same bits with and without the weights' own sigma.
  EXPECT_EQ(means[0], means[2]);
  EXPECT_EQ(means[1], means[3]);
  EXPECT_NE(means[1], lm(7, -0.5, 3.0).mean);  // particle 1's innovation moved it
}

// The evidence is the marginal likelihood of the observations: with two particles, the log of
// the mean of their robust likelihoods; with two islands of one particle, each island's is its
// particle's. It survives resampling (a second observation adds the log of the mean again).
TEST(SlamFilter, LogEvidenceIsTheMarginalLikelihood) {
  for (int islands : {1, 2}) {
    SlamOptions o = twoParticles(0.05, 0.01);
    o.slam_islands = islands;
    o.slam_resample_threshold = 1.0;
    SlamFilter f(o, MotionOptions{}, 5);
    const BearingSensor s;
    const SlamLandmark l = twoViewsOfSeven(f, 1e-12);
    const auto likelihood = [&](std::size_t i, double z) {
      const double e = wrapPi(z - s.bearing(f.state().poses[i], l.mean.head<2>()));
      return 0.99 * std::exp(-0.5 * e * e / 0.0025) / std::sqrt(2.0 * kPi * 0.0025) +
             0.01 / (2.0 * s.fov_half_rad);
    };
    const double z = s.bearing(f.state().poses[0], l.mean.head<2>());
    const double p0 = likelihood(0, z), p1 = likelihood(1, z);
    std::vector<int> conv;
    ASSERT_EQ(f.observe({{z, 7}}, s, &conv).size(), 1u);
    const double expected = std::log(0.5 * p0 + 0.5 * p1);
    EXPECT_NEAR(f.state().log_evidence, expected, 1e-9) << islands;
    const auto ev = f.islandLogEvidence();
    ASSERT_EQ(ev.size(), static_cast<std::size_t>(islands));
    if (islands == 2) {
      EXPECT_NEAR(ev[0], std::log(p0), 1e-9);
      EXPECT_NEAR(ev[1], std::log(p1), 1e-9);
      EXPECT_EQ(f.bestParticle(), 0u);
      EXPECT_FALSE(f.maybeResample());  // an island of one particle never needs to
    } else {
      EXPECT_EQ(ev[0], f.state().log_evidence);
      ASSERT_TRUE(f.maybeResample());  // N_eff / N = 0.63 < 1
      EXPECT_EQ(f.state().logw, std::vector<double>(2, 0.0));
    }
    const double z2 = z + 0.03;
    const double q0 = likelihood(0, z2), q1 = likelihood(1, z2);
    const auto w = f.normalizedWeights();
    ASSERT_EQ(f.observe({{z2, 7}}, s, &conv).size(), 1u);
    EXPECT_NEAR(f.state().log_evidence, expected + std::log(w[0] * q0 + w[1] * q1), 1e-6)
        << islands;
  }
}

// Islands resample among their own particles and keep their total weight.
TEST(SlamFilter, IslandsResampleWithinThemselvesAndKeepTheirWeight) {
  SlamOptions o;
  o.slam_particles = 6;
  o.slam_islands = 2;
  o.slam_resample_threshold = 1.0;
  SlamFilter f(o, MotionOptions{}, 3);
  f.init(Pose2(0, 0, 0), 0.0);
  for (std::size_t i = 0; i < 6; ++i) {
    f.state().maps[i].set(lm(1, static_cast<double>(i), 0));
    f.state().poses[i].x = static_cast<double>(i);
  }
  EXPECT_EQ(f.islandOf(2), 0u);
  EXPECT_EQ(f.islandOf(3), 1u);
  f.state().logw = {-60.0, 0.0, -50.0, -3.0, -2.0, -70.0};
  f.recordPaths(0.0);
  const auto before = f.islandLogEvidence();
  ASSERT_TRUE(f.maybeResample());
  const auto& st = f.state();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(st.poses[i].x, 1.0) << i;  // island 0: all from particle 1
    EXPECT_EQ(st.maps[i].find(1)->mean.x(), 1.0);
    EXPECT_EQ(st.logw[i], st.logw[0]);
  }
  for (std::size_t i = 3; i < 6; ++i) {
    EXPECT_TRUE(st.poses[i].x == 3.0 || st.poses[i].x == 4.0) << i;  // never from island 0
    EXPECT_EQ(st.logw[i], st.logw[3]);
  }
  EXPECT_EQ(*std::max_element(st.logw.begin(), st.logw.end()), 0.0);
  // Each island's weight, log(3 exp(logw)), is what it was: log(e^-60 + 1 + e^-50) against
  // log(e^-3 + e^-2 + e^-70).
  EXPECT_NEAR(st.logw[0] - st.logw[3], std::log(1.0 + std::exp(-50.0)) -
                                           std::log(std::exp(-3.0) + std::exp(-2.0)),
              1e-12);
  const auto after = f.islandLogEvidence();
  EXPECT_NEAR(after[0], before[0], 1e-9);
  EXPECT_NEAR(after[1], before[1], 1e-9);
  EXPECT_EQ(f.islandOf(f.bestParticle()), 0u);
}

// Per-particle candidates on the synthetic log: they convert in each particle's map, resampling
// shares them, and the run is bit-for-bit repeatable and steps back exactly through snapshots.
TEST(SlamFilter, LowVarianceResamplingSharesMaps) {
  SlamOptions o;
  o.slam_particles = 4;
  o.slam_resample_threshold = 1.0;
  SlamFilter f(o, MotionOptions{}, 3);
  f.init(Pose2(0, 0, 0), 0.0);
  for (std::size_t i = 0; i < 4; ++i) f.state().maps[i].set(lm(1, static_cast<double>(i), 0));
  f.state().logw = {0.0, -50.0, -50.0, -50.0};  // particle 0 holds all the weight
  f.recordPaths(0.0);
  ASSERT_TRUE(f.maybeResample());
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(f.state().maps[i].find(1)->mean.x(), 0.0);
    EXPECT_EQ(f.state().maps[i].root(), f.state().maps[0].root());  // shared, not copied
    EXPECT_EQ(f.state().paths[i], f.state().paths[0]);
    EXPECT_EQ(f.state().logw[i], 0.0);
  }
  f.setDeepCopyOnResample(true);
  f.state().logw = {0.0, -50.0, -50.0, -50.0};
  ASSERT_TRUE(f.maybeResample());
  EXPECT_NE(f.state().maps[1].root(), f.state().maps[0].root());
}

TEST(SlamMemory, HundredParticlesTenThousandLandmarks) {
  const long before = residentBytes();
  SlamOptions o;
  o.slam_particles = 100;
  o.slam_resample_threshold = 0.9;
  SlamFilter f(o, MotionOptions{}, 9);
  f.init(Pose2(0, 0, 0), 0.0);
  SlamMap m;
  for (int id = 0; id < 10000; ++id) {
    SlamLandmark l = lm(id, std::cos(id) * 50.0, std::sin(id) * 50.0);
    l.cov = Eigen::Matrix3d::Identity() * 0.1;
    l.descriptor.assign(64, 0.5f);
    m.set(l);
  }
  for (auto& pm : f.state().maps) pm = m;
  const BearingSensor s;
  Rng rng(3);
  for (int frame = 0; frame < 50; ++frame) {
    std::vector<std::pair<double, int>> z;
    for (int j = 0; j < 30; ++j)
      z.emplace_back(rng.uniform(-0.5, 0.5), static_cast<int>(rng.below(10000)));
    f.predict(Pose2(0, 0, 0), Pose2(0.01, 0.1, 0.01), 0.1);
    f.observe(z, s, nullptr);
    f.recordPaths(frame);
    f.maybeResample();
  }
  const long grown = residentBytes() - before;
  std::printf("resident growth %.1f MB\n", static_cast<double>(grown) / 1e6);
  EXPECT_EQ(f.state().maps[0].size(), 10000u);
  EXPECT_LT(grown, 200l * 1000 * 1000);
}

// The smoothed estimate against a direct computation over every particle: weights pi_k w_i /
// sum_{j in k} w_j with pi_k proportional to exp(temper E_k); each particle's whole path
// (slamPathPoses) averaged per instant (heading: circular mean); each landmark's mixture mean
// and covariance over its holders. Islands and one filter; temper 0, 0.5, 1; invalid tempers
// are refused; the run's last frame carries it.
TEST(SlamFilter, SmoothedIsTheWeightedMeanOfEveryParticlesPathAndMap) {
  const auto d = shortLog();
  for (int islands : {1, 4}) {
    SlamRunner a(*d, perParticleParams(islands));
    std::shared_ptr<const SlamSmoothed> last;
    while (!a.done()) {
      const auto r = a.stepNext();
      if (a.done()) last = r.smoothed;
      else EXPECT_FALSE(r.smoothed);
    }
    ASSERT_TRUE(last);
    const SlamFilter& f = a.filter();
    const SlamState& st = f.state();
    const std::size_t n = st.poses.size();
    // The last frame resampled or not, the estimate came from the weights before: recompute it
    // from the state after, and compare against the direct computation on the same state.
    for (double temper : {0.0, 0.5, 1.0}) {
      const SlamSmoothed sm = f.smoothed(temper);
      const auto ev = f.islandLogEvidence();
      ASSERT_EQ(sm.island_weights.size(), ev.size());
      const double emax = *std::max_element(ev.begin(), ev.end());
      double psum = 0.0;
      for (double e : ev) psum += std::exp(temper * (e - emax));
      std::vector<double> W(n);
      for (std::size_t k = 0; k < ev.size(); ++k) {
        EXPECT_NEAR(sm.island_weights[k], std::exp(temper * (ev[k] - emax)) / psum, 1e-12);
        double wsum = 0.0;
        for (std::size_t i = 0; i < n; ++i)
          if (f.islandOf(i) == k) wsum += std::exp(st.logw[i]);
        for (std::size_t i = 0; i < n; ++i)
          if (f.islandOf(i) == k) W[i] = sm.island_weights[k] * std::exp(st.logw[i]) / wsum;
      }
      std::vector<std::vector<TimedPose>> paths;
      for (std::size_t i = 0; i < n; ++i) paths.push_back(slamPathPoses(st.paths[i]));
      ASSERT_EQ(sm.path.size(), paths[0].size());
      for (std::size_t t = 0; t < sm.path.size(); t += 7) {
        double x = 0, y = 0, c = 0, sn = 0;
        for (std::size_t i = 0; i < n; ++i) {
          x += W[i] * paths[i][t].pose.x;
          y += W[i] * paths[i][t].pose.y;
          c += W[i] * std::cos(paths[i][t].pose.beta);
          sn += W[i] * std::sin(paths[i][t].pose.beta);
        }
        EXPECT_EQ(sm.path[t].t, paths[0][t].t);
        ASSERT_NEAR(sm.path[t].pose.x, x, 1e-9) << t;
        ASSERT_NEAR(sm.path[t].pose.y, y, 1e-9) << t;
        ASSERT_NEAR(sm.path[t].pose.beta, std::atan2(sn, c), 1e-9) << t;
      }
      ASSERT_FALSE(sm.map.empty());
      for (const SlamLandmark& l : sm.map) {
        double ws = 0;
        Eigen::Vector3d m = Eigen::Vector3d::Zero();
        std::vector<std::pair<double, SlamLandmark>> held;
        for (std::size_t i = 0; i < n; ++i)
          st.maps[i].forEach([&](const SlamLandmark& q) {
            if (q.id == l.id) held.push_back({W[i], q});
          });
        for (const auto& [w, q] : held) {
          ws += w;
          m += w * q.mean;
        }
        m /= ws;
        Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
        for (const auto& [w, q] : held) C += w / ws * (q.cov + (q.mean - m) * (q.mean - m).transpose());
        EXPECT_LT((l.mean - m).norm(), 1e-9) << l.id;
        EXPECT_LT((l.cov - C).norm(), 1e-9) << l.id;
      }
    }
    EXPECT_THROW(f.smoothed(-0.1), Error);
    EXPECT_THROW(f.smoothed(1.5), Error);
    // The run's own estimate maps every landmark and beats dead reckoning as the best path does.
    EXPECT_EQ(last->map.size(), d->landmarks()->size()) << islands;
    const auto es = evaluateTrajectory(d->groundTruthTrack(), last->path);
    const auto eo = evaluateTrajectory(d->groundTruthTrack(), d->odometryTrack());
    EXPECT_LT(es.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse) << islands;
  }
}

// One island: no island metrics (the islands chart then says so).
