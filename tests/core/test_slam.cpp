// FastSLAM: the copy-on-write map, the shared path tree, Davison's candidate initialization on
// exact data, the filter on the synthetic bearing log, determinism, snapshot/restore through a
// Session, memory at 100 particles x 10^4 landmarks, parameter rules and the CLI.
// The MRCLAM numbers are in test_slam_mrclam.cpp.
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
#include "test_support.h"

using namespace monoscope;

namespace {

SlamLandmark lm(int id, double x, double y) {
  SlamLandmark l;
  l.id = id;
  l.mean = Eigen::Vector3d(x, y, 0.0);
  return l;
}

// Two particles with the bearing sigma and outlier weight given: the weight tests' options.
SlamOptions twoParticles(double bearingSigma, double outlierWeight) {
  SlamOptions o;
  o.slam_particles = 2;
  o.slam_bearing_sigma = bearingSigma;
  o.slam_outlier_weight = outlierWeight;
  return o;
}

// Starts f's two particles at the origin with landmark 7 at (-0.5, 3) of covariance var * I
// in both maps and turns particle 1 by 0.1 rad; returns the landmark.
SlamLandmark twoViewsOfSeven(SlamFilter& f, double var) {
  f.init(Pose2(0, 0, 0), 0.0);
  SlamLandmark l = lm(7, -0.5, 3.0);
  l.cov = var * Eigen::Matrix3d::Identity();
  for (std::size_t i = 0; i < 2; ++i) f.state().maps[i].set(l);
  f.state().poses[1].beta += 0.1;
  return l;
}

ParamSet demoParams(int particles = 100) {
  ParamSet p;
  p.setOrThrow("slam_particles", static_cast<double>(particles));
  p.setOrThrow("alpha_for", 0.1);
  p.setOrThrow("alpha_side", 0.1);
  p.setOrThrow("alpha_rot", 0.1);
  p.setOrThrow("alpha_rot_for", 0.04);
  p.setOrThrow("slam_bearing_sigma", 0.02);
  p.setOrThrow("slam_hyp_max_depth", 10.0);
  p.setOrThrow("slam_time_sigma_xy", 0.005);
  p.setOrThrow("slam_time_sigma_beta", 0.005);
  return p;
}

// The 60 s synthetic log, run with 40 particles and per-particle candidates (plus `islands`).
std::unique_ptr<MemoryDataset> shortLog() {
  SyntheticLogOptions so;
  so.duration_s = 60;
  return makeSyntheticBearingLog(so);
}
ParamSet perParticleParams(int islands) {
  ParamSet p = demoParams(40);
  p.setOrThrow("slam_candidates", std::string("particle"));
  p.setOrThrow("slam_islands", static_cast<double>(islands));
  return p;
}
// Two runs of d with the same parameters gave the same bits; the first mapped every landmark
// and halved dead reckoning's ATE.
void expectRepeatsAndMaps(const Dataset& d, const SlamRunSummary& sa, const SlamRunSummary& sb) {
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
StepBack stepBack(const Dataset& d, const ParamSet& p, std::size_t frame, std::size_t beyond) {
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

long residentBytes() {
  std::ifstream f("/proc/self/statm");
  long size = 0, rss = 0;
  f >> size >> rss;
  return rss * sysconf(_SC_PAGESIZE);
}

}  // namespace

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
TEST(SlamRunner, PerParticleCandidatesMapRepeatAndStepBack) {
  const auto d = shortLog();
  const ParamSet p = perParticleParams(1);
  SlamRunner a(*d, p), b(*d, p);
  expectRepeatsAndMaps(*d, runSlam(a), runSlam(b));
  const StepBack steps = stepBack(*d, p, 50, 120);
  const auto* f50 = dynamic_cast<const SlamFrameResult*>(steps.first.get());
  ASSERT_NE(f50, nullptr);
  const std::vector<Pose2> parts = f50->particles;
  const std::size_t cands = f50->candidate_count;
  const auto* back = dynamic_cast<const SlamFrameResult*>(steps.back.get());
  const auto* g = dynamic_cast<const SlamFrameResult*>(steps.again.get());
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->particles, parts);
  EXPECT_EQ(g->candidate_count, cands);
  ASSERT_NE(back, nullptr);
  EXPECT_EQ(back->particles, parts);
}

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

TEST(SlamRunner, DemoLogMapsAndBeatsDeadReckoning) {
  SyntheticLogOptions so;
  auto d = makeSyntheticBearingLog(so);
  SlamRunner r(*d, demoParams());
  const SlamRunSummary s = runSlam(r);
  EXPECT_EQ(s.frames, d->size());
  EXPECT_EQ(s.map.size(), d->landmarks()->size());
  EXPECT_EQ(s.best_path.size(), d->size());
  const auto eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
  std::vector<TimedPose> odo = d->odometryTrack();
  const auto eo = evaluateTrajectory(d->groundTruthTrack(), odo);
  std::printf("demo: best ATE %.3f m, dead reckoning %.3f m\n", eb.ate_aligned_m.rmse,
              eo.ate_aligned_m.rmse);
  EXPECT_LT(eb.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse);
  auto e = landmarkErrors(s.map, *d->landmarks(), eb.align_rotation_rad, eb.align_translation_m);
  std::sort(e.begin(), e.end());
  EXPECT_LT(e[e.size() / 2], 1.0);
}

// FastSLAM 2.0's measurement-informed proposal needs far fewer particles than 1.0's motion
// proposal: with 3 particles over 5 seeds its mean ATE is at most 0.8 of 1.0's (measured: 0.155
// against 0.319 m), and it is deterministic. (With 10 particles and these alphas the two are
// alike, 0.126 against 0.119 m: the proposal pays when particles are scarce.)
TEST(SlamRunner, FastSlam2BeatsFastSlam1WithFewParticles) {
  SyntheticLogOptions so;
  auto d = makeSyntheticBearingLog(so);
  double sum1 = 0.0, sum2 = 0.0;
  for (int seed = 42; seed < 47; ++seed) {
    ParamSet p = demoParams(3);
    p.setOrThrow("seed", static_cast<double>(seed));
    SlamRunner r1(*d, p);
    const double a1 = evaluateTrajectory(d->groundTruthTrack(), runSlam(r1).best_path).ate_aligned_m.rmse;
    p.setOrThrow("slam_proposal", std::string("fastslam2"));
    SlamRunner r2(*d, p);
    const double a2 = evaluateTrajectory(d->groundTruthTrack(), runSlam(r2).best_path).ate_aligned_m.rmse;
    std::printf("seed %d, 3 particles: ATE fastslam1 %.3f m, fastslam2 %.3f m\n", seed, a1, a2);
    sum1 += a1;
    sum2 += a2;
  }
  EXPECT_LT(sum2, 0.8 * sum1);
  ParamSet p = demoParams(3);
  p.setOrThrow("slam_proposal", std::string("fastslam2"));
  SlamRunner a(*d, p), b(*d, p);
  const auto sa = runSlam(a), sb = runSlam(b);
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k) EXPECT_EQ(sa.best_path[k].pose, sb.best_path[k].pose);
}

// Ids dropped: each particle associates the bearings by the Hungarian method, clutter included.
TEST(SlamRunner, IdsDroppedHungarianMapsTheDemoLogWithClutter) {
  SyntheticLogOptions so;
  so.clutter = 1;  // one spurious bearing per frame
  auto d = makeSyntheticBearingLog(so);
  ParamSet p = demoParams();
  p.setOrThrow("slam_association", std::string("hungarian"));
  SlamRunner r(*d, p);
  const SlamRunSummary s = runSlam(r);
  const auto eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
  const auto eo = evaluateTrajectory(d->groundTruthTrack(), d->odometryTrack());
  auto e = landmarkErrorsNearest(s.map, *d->landmarks(), eb.align_rotation_rad, eb.align_translation_m);
  std::sort(e.begin(), e.end());
  std::vector<double> tr;  // each true landmark: its nearest mapped one
  for (const Landmark& t : d->landmarks()->landmarks) {
    double b = 1e9;
    for (const SlamLandmark& l : s.map) {
      const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), eb.align_rotation_rad, eb.align_translation_m);
      b = std::min(b, std::hypot(a.x - t.position.x(), a.y - t.position.y()));
    }
    tr.push_back(b);
  }
  std::sort(tr.begin(), tr.end());
  std::printf("ids dropped, 1 clutter bearing per frame: best ATE %.3f m (dead reckoning %.3f m), "
              "%zu landmarks mapped (%zu true); median error to the nearest true one %.3f m; each "
              "true one to its nearest mapped one: median %.3f m, max %.3f m\n",
              eb.ate_aligned_m.rmse, eo.ate_aligned_m.rmse, s.map.size(), d->landmarks()->size(),
              e.empty() ? -1.0 : e[e.size() / 2], tr[tr.size() / 2], tr.back());
  // What holds (measured 0.047 against 0.504 m; 45 landmarks for 12 true: clutter converts into
  // spurious landmarks, docs/slam.md): the path beats dead reckoning and every true landmark
  // has a mapped one within 1.5 m, half of them within 0.3 m.
  EXPECT_LT(eb.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse);
  EXPECT_LT(tr[tr.size() / 2], 0.3);
  EXPECT_LT(tr.back(), 1.5);
  // fastslam2 needs ids: refused with the rule named.
  p.setOrThrow("slam_proposal", std::string("fastslam2"));
  try {
    SlamRunner bad(*d, p);
    ADD_FAILURE() << "accepted fastslam2 with ids dropped";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("slam_proposal"), std::string::npos) << err.what();
  }
}

TEST(SlamRunner, SameSeedSameBitsOtherSeedDiffers) {
  SyntheticLogOptions so;
  auto d = makeSyntheticBearingLog(so);
  ParamSet p = demoParams(50);
  SlamRunner a(*d, p), b(*d, p);
  const auto sa = runSlam(a), sb = runSlam(b);
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k) {
    EXPECT_EQ(sa.best_path[k].pose, sb.best_path[k].pose);
    EXPECT_EQ(sa.mean_track[k].pose, sb.mean_track[k].pose);
  }
  ASSERT_EQ(sa.map.size(), sb.map.size());
  for (std::size_t i = 0; i < sa.map.size(); ++i) {
    EXPECT_EQ(sa.map[i].mean, sb.map[i].mean);
    EXPECT_EQ(sa.map[i].cov, sb.map[i].cov);
  }
  p.setOrThrow("seed", 43.0);
  SlamRunner c(*d, p);
  const auto sc = runSlam(c);
  EXPECT_NE(sc.mean_track.back().pose, sa.mean_track.back().pose);
}

// A frame's island_log_evidence and the metrics the GUI's islands chart reads from it: one
// entry per island whose mixture (prior mass 1 / K each) is log_evidence; best_island; each
// island's log Bayes factor against the leader (the leader's 0); the leader's margin over the
// runner-up. Without islands: log_evidence alone and none of those metrics.
void expectIslandMetrics(const SlamFrameResult& r, std::size_t K) {
  const auto& ev = r.island_log_evidence;
  ASSERT_EQ(ev.size(), K) << "frame " << r.frame;
  auto metric = [&](const std::string& name) -> std::optional<double> {
    for (const auto& [n, v] : r.metrics)
      if (n == name) return v;
    return std::nullopt;
  };
  if (K == 1) {
    EXPECT_EQ(ev[0], r.log_evidence);
    EXPECT_FALSE(metric("best_island"));
    EXPECT_FALSE(metric("island_margin"));
    EXPECT_FALSE(metric("island_bf_0"));
    return;
  }
  std::vector<double> sorted = ev;
  std::sort(sorted.rbegin(), sorted.rend());
  double mix = 0.0;
  for (double e : ev) mix += std::exp(e - sorted[0]) / static_cast<double>(K);
  EXPECT_NEAR(sorted[0] + std::log(mix), r.log_evidence, 1e-9 * (1.0 + std::abs(r.log_evidence)))
      << "frame " << r.frame;
  ASSERT_TRUE(metric("best_island")) << "frame " << r.frame;
  EXPECT_EQ(*metric("best_island"), static_cast<double>(r.best_island));
  ASSERT_TRUE(metric("island_margin"));
  EXPECT_EQ(*metric("island_margin"), sorted[0] - sorted[1]);
  for (std::size_t k = 0; k < K; ++k) {
    const auto bf = metric("island_bf_" + std::to_string(k));
    ASSERT_TRUE(bf) << k;
    EXPECT_EQ(*bf, ev[k] - sorted[0]);
  }
  EXPECT_FALSE(metric("island_bf_" + std::to_string(K)));
}

// Islands on the synthetic log: the run maps and beats dead reckoning, repeats bit for bit, and
// the frame result names the best particle's island and carries each island's evidence.
TEST(SlamRunner, IslandsMapRepeatAndNameTheBestIsland) {
  const auto d = shortLog();
  const ParamSet p = perParticleParams(4);
  SlamRunner a(*d, p), b(*d, p);
  std::vector<std::size_t> islands;
  std::vector<double> evidence;
  const auto sa = runSlam(a, [&](const SlamFrameResult& r) {
    islands.push_back(r.best_island);
    evidence.push_back(r.log_evidence);
    EXPECT_EQ(r.best_island, a.filter().islandOf(r.best));
    expectIslandMetrics(r, 4);
  });
  expectRepeatsAndMaps(*d, sa, runSlam(b));
  EXPECT_LT(*std::max_element(islands.begin(), islands.end()), 4u);
  EXPECT_TRUE(std::isfinite(evidence.back()));
  EXPECT_NE(evidence.back(), 0.0);
  const auto ev = a.filter().islandLogEvidence();
  ASSERT_EQ(ev.size(), 4u);
  // The whole filter's evidence is the mixture of the islands', each with prior mass 1/4.
  double m = *std::max_element(ev.begin(), ev.end()), sum = 0.0;
  for (double e : ev) sum += 0.25 * std::exp(e - m);
  EXPECT_NEAR(a.filter().state().log_evidence, m + std::log(sum), 1e-6);
}

TEST(SlamRunner, SessionStepsBackExactly) {
  SyntheticLogOptions so;
  so.duration_s = 40;
  auto d = makeSyntheticBearingLog(so);
  const ParamSet p = demoParams(30);
  const StepBack sb = stepBack(*d, p, 60, 150);
  ASSERT_NE(sb.first, nullptr);
  const auto* f60 = dynamic_cast<const SlamFrameResult*>(sb.first.get());
  ASSERT_NE(f60, nullptr);
  EXPECT_GT(f60->landmark_count + f60->candidate_count, 0u);
  const Pose2 e60 = f60->estimate;
  const std::vector<Pose2> parts = f60->particles;
  // The fresh session recomputed frame 60 from a snapshot.
  const auto* g = dynamic_cast<const SlamFrameResult*>(sb.again.get());
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->estimate, e60);
  EXPECT_EQ(g->particles, parts);
  EXPECT_EQ(dynamic_cast<const SlamFrameResult*>(sb.back.get())->estimate, e60);
  // Stepping out of order is refused with a clear error.
  SlamRunner r(*d, p);
  EXPECT_THROW(r.step(3), Error);
  {
    struct Other : FilterState {
      std::size_t bytes() const override { return 0; }
    } other;
    EXPECT_THROW(r.restore(other), Error);
  }
}

TEST(SlamRunner, RefusesLogsWithoutBearings) {
  MemoryDataset d;
  Frame f;
  f.t = 0;
  d.frames.push_back(f);
  d.info_.name = "no-bearings";
  d.finalize();
  EXPECT_THROW(SlamRunner(d, ParamSet()), Error);
}

// 100 particles sharing maps of 10^4 landmarks, each particle then updating its own landmarks
// over 50 frames with resampling: resident memory grows by far less than 200 MB.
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
TEST(SlamRunner, OneIslandHasNoIslandMetrics) {
  const auto d = shortLog();
  SlamRunner a(*d, perParticleParams(1));
  for (int k = 0; k < 50 && !a.done(); ++k) expectIslandMetrics(a.stepNext(), 1);
}

// With islands the CLI writes islands.csv: the best island and each island's log evidence per
// frame, the last row the evidence the summary line prints. Times keep their fractions on a log
// stamped in Unix seconds (as MRCLAM is), in islands.csv, frames.csv and localize's outputs.
TEST(SlamCli, IslandsCsvAndTimesInUnixSeconds) {
  auto d = shortLog();
  const double t0 = 1248444189.0;
  for (auto& f : d->frames) {
    f.t += t0;
    for (auto& b : f.bearings) b.t += t0;
  }
  for (auto& g : d->ground_truth_track) g.t += t0;
  d->finalize();
  const std::string log = test::tempDir("slam_unix_log"), dir = test::tempDir("slam_islands_cli");
  writeNativeLog(*d, log);
  const auto r = test::runCommand(test::cliPath() + " slam --dataset " + log +
                                  " --set slam_particles=40 --set slam_candidates=particle"
                                  " --set slam_islands=4 --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::ifstream in(dir + "/islands.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "frame,t,best_island,log_evidence_0,log_evidence_1,log_evidence_2,log_evidence_3");
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) row.push_back(std::stod(c));
    ASSERT_EQ(row.size(), 7u) << line;
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), d->size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_NEAR(rows[k][1], d->frame(k).t, 1e-5) << "frame " << k;
    EXPECT_LT(rows[k][2], 4.0);
  }
  const auto& last = rows.back();
  const auto best = std::max_element(last.begin() + 3, last.end()) - (last.begin() + 3);
  char want[64];
  std::snprintf(want, sizeof want, "(island %td of 4: %.3f)", best, last[3 + best]);
  EXPECT_NE(r.out.find(want), std::string::npos) << r.out << " lacks " << want;
  // Each island's heaviest path. Unless the last frame resampled, the best particle is the
  // heaviest of its island, so that island's path is best.tum.
  std::vector<std::vector<TimedPose>> paths;
  for (int k = 0; k < 4; ++k) {
    paths.push_back(readTrajectory(dir + "/island_" + std::to_string(k) + ".tum"));
    ASSERT_EQ(paths.back().size(), d->size()) << k;
  }
  EXPECT_NE(paths[0].back().pose, paths[1].back().pose);
  const auto bestPath = readTrajectory(dir + "/best.tum");
  const std::string frames = test::readFile(dir + "/frames.csv");
  const std::string lastFrame = frames.substr(frames.rfind('\n', frames.size() - 2) + 1);
  std::vector<std::string> cols;
  std::stringstream fs(lastFrame);
  for (std::string c; std::getline(fs, c, ',');) cols.push_back(c);
  ASSERT_EQ(cols.size(), 21u) << lastFrame;
  std::cerr << "last frame resampled: " << cols[10] << ", best island " << last[2] << "\n";
  if (cols[10] == "0") {
    const auto& mine = paths[static_cast<std::size_t>(last[2])];
    for (std::size_t k = 0; k < mine.size(); ++k) ASSERT_EQ(mine[k].pose, bestPath[k].pose) << k;
    // And its map is map.txt (the files differ in their header line only).
    auto body = [](const std::string& t) { return t.substr(t.find('\n') + 1); };
    const std::string mapTxt = test::readFile(dir + "/map.txt");
    EXPECT_GT(std::count(mapTxt.begin(), mapTxt.end(), '\n'), 10);
    EXPECT_EQ(body(test::readFile(dir + "/island_" + std::to_string(static_cast<int>(last[2])) +
                                  "_map.txt")),
              body(mapTxt));
  }
  for (int k = 0; k < 4; ++k)
    EXPECT_FALSE(test::readFile(dir + "/island_" + std::to_string(k) + "_map.txt").empty()) << k;
  // frames.csv: the same times.
  std::ifstream fr(dir + "/frames.csv");
  std::getline(fr, line);
  for (std::size_t k = 0; k < 3 && std::getline(fr, line); ++k)
    EXPECT_NEAR(std::stod(line.substr(line.find(',') + 1)), d->frame(k).t, 1e-5) << line;
  // localize: trajectory.tum and frames.csv.
  const std::string loc = test::tempDir("localize_unix_cli");
  const auto lr = test::runCommand(test::cliPath() + " localize --dataset " + log +
                                   " --set mcl_particles=500 --out " + loc);
  ASSERT_EQ(lr.exitCode, 0) << lr.err;
  const auto tum = readTrajectory(loc + "/trajectory.tum");
  ASSERT_EQ(tum.size(), d->size());
  EXPECT_NEAR(tum[1].t, d->frame(1).t, 1e-5);
  std::ifstream lf(loc + "/frames.csv");
  std::getline(lf, line);
  std::getline(lf, line);
  std::getline(lf, line);
  EXPECT_NEAR(std::stod(line.substr(line.find(',') + 1)), d->frame(1).t, 1e-5) << line;
}

TEST(SlamCli, DemoWritesOutputs) {
  const std::string dir = test::tempDir("slam_cli");
  const auto r = test::runCommand(test::cliPath() + " slam --demo --set slam_particles=30 "
                                  "--set slam_hyp_max_depth=10 --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("ATE RMSE aligned"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("slam: 100%"), std::string::npos);
  for (const char* f : {"best.tum", "mean.tum", "map.txt", "frames.csv", "params.json"})
    EXPECT_FALSE(test::readFile(dir + "/" + f).empty()) << f;
  EXPECT_EQ(readTrajectory(dir + "/best.tum").size(), readTrajectory(dir + "/mean.tum").size());
  const auto bad = test::runCommand(test::cliPath() + " slam --demo --set slam_hyp_min_depth=9 "
                                    "--out " + dir);
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("slam_hyp_min_depth"), std::string::npos) << bad.err;
  const auto usage = test::runCommand(test::cliPath() + " slam --demo");
  EXPECT_EQ(usage.exitCode, 2);
}
