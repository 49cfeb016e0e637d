// The SLAM room's parts alone: the depth histogram's free functions (slam_histogram.h), the
// modes parsed once from the CHOICE parameters (slam_options.h), the shared estimate
// (estimation.h), and the runner and MCL localizer over logs with long time gaps or nanosecond
// stamps (odometry_feed.h).
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/estimation.h"
#include "monoscope/localization.h"
#include "monoscope/slam.h"

using namespace monoscope;

namespace {

HistogramOptions hist(int count, HistogramOptions::Spacing sp, HistogramOptions::Prior pr) {
  HistogramOptions h;
  h.count = count;
  h.min_depth_m = 1.0;
  h.max_depth_m = 4.0;
  h.spacing = sp;
  h.prior = pr;
  h.init_min_hyps = 1;
  return h;
}

}  // namespace

TEST(SlamHistogram, HypothesesUniformOrInverseInDepth) {
  using S = HistogramOptions::Spacing;
  using P = HistogramOptions::Prior;
  SlamCandidate u, v;
  setDepthHypotheses(hist(4, S::Uniform, P::Depth), &u);
  ASSERT_EQ(u.depth_m.size(), 4u);
  EXPECT_DOUBLE_EQ(u.depth_m[0], 1.0);
  EXPECT_DOUBLE_EQ(u.depth_m[1], 2.0);
  EXPECT_DOUBLE_EQ(u.depth_m[3], 4.0);
  EXPECT_EQ(u.alive, 4);
  EXPECT_DOUBLE_EQ(u.weight[2], 0.25);
  EXPECT_DOUBLE_EQ(u.mean_depth_m, 2.5);
  setDepthHypotheses(hist(4, S::Inverse, P::Depth), &v);
  // Uniform in 1 / depth: 1, 0.75, 0.5, 0.25.
  EXPECT_DOUBLE_EQ(v.depth_m[1], 1.0 / 0.75);
  EXPECT_DOUBLE_EQ(v.depth_m[2], 2.0);
  EXPECT_DOUBLE_EQ(v.depth_m[3], 4.0);
}

TEST(SlamHistogram, PriorMassIsTheCellWidthInDepthOrLogDepth) {
  using S = HistogramOptions::Spacing;
  using P = HistogramOptions::Prior;
  SlamCandidate c;
  const HistogramOptions depth = hist(4, S::Inverse, P::Depth);
  setDepthHypotheses(depth, &c);
  // Hypothesis 2 (2 m) spans (d[1], d[3]) = (4/3, 4): width 8/3; over its depth: 4/3.
  EXPECT_DOUBLE_EQ(histogramPriorMass(depth, c, 2), 4.0 - 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(histogramPriorMass(hist(4, S::Inverse, P::Log), c, 2), (4.0 - 4.0 / 3.0) / 2.0);
  EXPECT_DOUBLE_EQ(histogramPriorMass(hist(4, S::Inverse, P::Spacing), c, 2), 1.0);
  // Uniform spacing under the depth prior: every cell alike.
  EXPECT_DOUBLE_EQ(histogramPriorMass(hist(4, S::Uniform, P::Depth), c, 2), 1.0);
}

TEST(SlamHistogram, ReweightPrunesRenormalisesAndConverges) {
  using S = HistogramOptions::Spacing;
  using P = HistogramOptions::Prior;
  HistogramOptions h = hist(5, S::Uniform, P::Depth);
  h.prune = 0.1;
  h.init_ratio = 0.05;
  SlamCandidate c;
  setDepthHypotheses(h, &c);
  // Hypothesis 2 (2.5 m) 100 times likelier than 1 and 3; 0 and 4 impossible.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> lw = {-inf, std::log(0.01), 0.0, std::log(0.01), -inf};
  EXPECT_TRUE(reweightHistogram(h, c, lw));  // only hypothesis 2 left above 0.1 of the largest
  EXPECT_EQ(c.alive, 1);
  EXPECT_DOUBLE_EQ(c.weight[2], 1.0);
  EXPECT_DOUBLE_EQ(c.mean_depth_m, 2.5);
  EXPECT_DOUBLE_EQ(c.sigma_depth_m, 0.0);
  // Nothing left with a likelihood: every hypothesis pruned, no conversion.
  SlamCandidate d;
  setDepthHypotheses(h, &d);
  EXPECT_FALSE(reweightHistogram(h, d, std::vector<double>(5, -inf)));
  EXPECT_EQ(d.alive, 0);
  // init_bounded: still open towards the far end, so no conversion.
  h.init_bounded = true;
  h.init_ratio = 10.0;
  SlamCandidate e;
  setDepthHypotheses(h, &e);
  EXPECT_FALSE(reweightHistogram(h, e, std::vector<double>(5, 0.0)));
  h.init_bounded = false;
  EXPECT_TRUE(reweightHistogram(h, e, std::vector<double>(5, 0.0)));
}

TEST(SlamModes, ParsedOnceFromTheChoices) {
  SlamOptions o;
  SlamModes m = SlamModes::from(o);
  EXPECT_EQ(m.candidates, SlamModes::Candidates::Shared);
  EXPECT_EQ(m.association, SlamModes::Association::Ids);
  EXPECT_EQ(m.proposal, SlamModes::Proposal::FastSlam1);
  o.slam_candidates = "particle";
  o.slam_proposal = "fastslam2";
  m = SlamModes::from(o);
  EXPECT_EQ(m.candidates, SlamModes::Candidates::Particle);
  EXPECT_EQ(m.proposal, SlamModes::Proposal::FastSlam2);
  o.slam_association = "nearest";
  EXPECT_THROW(SlamModes::from(o), Error);
  SlamOptions q;
  q.slam_hyp_prior = "flat";
  EXPECT_THROW(HistogramOptions::from(q), Error);
  const HistogramOptions h = HistogramOptions::from(SlamOptions());
  EXPECT_EQ(h.count, 100);
  EXPECT_EQ(h.prior, HistogramOptions::Prior::Depth);
}

TEST(PoseEstimate, WeightedMeanWithCircularHeading) {
  const std::vector<Pose2> poses = {Pose2(0, 0, 0.1), Pose2(2, 0, 2 * kPi - 0.1)};
  const PoseEstimate e = weightedPoseEstimate(poses, {0.5, 0.5});
  EXPECT_DOUBLE_EQ(e.mean.x, 1.0);
  EXPECT_NEAR(wrapPi(e.mean.beta), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(e.cov(0, 0), 1.0);
  EXPECT_NEAR(e.cov(2, 2), 0.01, 1e-12);
  EXPECT_EQ(weightedPoseEstimate({}, {}).cov, Eigen::Matrix3d::Zero());
}

// ---------------------------------------------------------------- time gaps

namespace {

// Two frames gap_s apart from t0, a landmark at (0, 3) seen straight ahead in both.
std::unique_ptr<MemoryDataset> gapLog(double t0, double gap_s) {
  auto owned = std::make_unique<MemoryDataset>();
  MemoryDataset& d = *owned;
  d.info_.name = "gap-log";
  d.bearing_sensor = BearingSensor{};
  LandmarkMap map;
  Landmark l;
  l.id = 1;
  l.position = Eigen::Vector3d(0.0, 3.0, 0.0);
  map.landmarks.push_back(l);
  d.landmark_map = map;
  for (int k = 0; k < 2; ++k) {
    Frame f;
    f.index = static_cast<std::size_t>(k);
    f.t = t0 + k * gap_s;
    f.odometry = Pose2(0.0, 0.1 * k, 0.0);
    f.ground_truth = f.odometry;
    BearingObservation b;
    b.t = f.t;
    b.landmark_id = 1;
    f.bearings.push_back(b);
    d.frames.push_back(f);
  }
  d.finalize();
  return owned;
}

}  // namespace

TEST(SlamTimeGaps, TwoFramesTenToTheFiveSecondsApartFinish) {
  const auto log = gapLog(1.7e9, 1e5);
  const MemoryDataset& d = *log;
  ParamSet p;
  p.setOrThrow("slam_particles", 200.0);
  SlamRunner r(d, p);
  const SlamRunSummary s = runSlam(r);
  EXPECT_EQ(s.frames, 2u);
  ASSERT_EQ(r.cursor().feed.t, 1.7e9 + 1e5);
}

TEST(SlamTimeGaps, NanosecondStampsAreRefused) {
  const auto log = gapLog(1.7e18, 1e8);
  try {
    SlamRunner r(*log, ParamSet());
    FAIL() << "accepted stamps of 1.7e18 s";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("slam_step_max_s"), std::string::npos) << e.what();
  }
}

TEST(MclTimeGaps, TwoFramesTenToTheFiveSecondsApartFinishAndNanosecondsAreRefused) {
  const auto log = gapLog(1.7e9, 1e5);
  const ParamSet p;  // 2000 particles: 36 s for this gap in steps of 0.25 s
  MclLocalizer loc(*log, p, false);
  while (!loc.done()) loc.step();
  EXPECT_EQ(loc.state().t, 1.7e9 + 1e5);
  try {
    const auto ns = gapLog(1.7e18, 1e8);
    MclLocalizer bad(*ns, p, false);
    FAIL() << "accepted stamps of 1.7e18 s";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mcl_step_max_s"), std::string::npos) << e.what();
  }
}
