// Motion models: statistical tests against the analytic means and spreads, exact where the
// model is exact (zero motion, noise-free components), the backward-step property, and
// determinism.
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/geometry.h"
#include "monoscope/error.h"
#include "monoscope/motion.h"
#include "monoscope/odometry_feed.h"

using namespace monoscope;

namespace {

constexpr std::size_t kN = 100000;

struct Stats {
  double mx = 0, my = 0, mb = 0;  // means (beta as wrapPi around `ref`)
  double sx = 0, sy = 0, sb = 0;  // standard deviations
};

Stats stats(const std::vector<Pose2>& v, double betaRef) {
  Stats s;
  const double n = static_cast<double>(v.size());
  for (const auto& p : v) {
    s.mx += p.x;
    s.my += p.y;
    s.mb += wrapPi(p.beta - betaRef);
  }
  s.mx /= n;
  s.my /= n;
  s.mb /= n;
  for (const auto& p : v) {
    s.sx += (p.x - s.mx) * (p.x - s.mx);
    s.sy += (p.y - s.my) * (p.y - s.my);
    const double db = wrapPi(p.beta - betaRef) - s.mb;
    s.sb += db * db;
  }
  s.sx = std::sqrt(s.sx / (n - 1));
  s.sy = std::sqrt(s.sy / (n - 1));
  s.sb = std::sqrt(s.sb / (n - 1));
  s.mb += betaRef;
  return s;
}

std::vector<Pose2> run(const MotionModel& m, const Pose2& start, const Pose2& odomPrev,
                       const Pose2& odomCur, std::uint64_t seed = 42, std::size_t n = kN) {
  std::vector<Pose2> v(n, start);
  Rng rng(seed);
  m.propagate(odomPrev, odomCur, v.data(), v.size(), rng);
  return v;
}

MotionOptions testOptions() {
  MotionOptions o;
  o.alpha_for = 0.1;
  o.alpha_side = 0.2;
  o.alpha_rot = 0.15;
  o.alpha_rot_for = 0.05;
  o.rfr_alpha1 = 0.05;
  o.rfr_alpha2 = 0.03;
  o.rfr_alpha3 = 0.08;
  o.rfr_alpha4 = 0.02;
  return o;
}

// Tolerance for a sample mean: 5 standard errors.
double meanTol(double sigma) { return 5.0 * sigma / std::sqrt(double(kN)); }
// Tolerance for a sample standard deviation: 5 standard errors, sigma / sqrt(2N).
double sdTol(double sigma) { return 5.0 * sigma / std::sqrt(2.0 * double(kN)); }

}  // namespace

TEST(Geometry, WrapPiIsHalfOpenAtMinusPi) {
  EXPECT_DOUBLE_EQ(wrapPi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrapPi(-kPi), kPi);
  EXPECT_NEAR(wrapPi(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(wrapPi(-0.001), -0.001, 1e-15);
  EXPECT_NEAR(wrapTwoPi(-0.001), kTwoPi - 0.001, 1e-12);
  EXPECT_EQ(wrapTwoPi(0.0), 0.0);
  EXPECT_LT(wrapTwoPi(-1e-18), kTwoPi);
}

TEST(Geometry, HeadingConventionForwardIsPlusYAtZero) {
  Pose2 p(1, 2, 0);
  Pose2 q = p.compose(0, 1, 0);
  EXPECT_DOUBLE_EQ(q.x, 1);
  EXPECT_DOUBLE_EQ(q.y, 3);
  Pose2 r = Pose2(0, 0, kPi / 2).compose(0, 1, 0);  // counter-clockwise quarter turn faces -x
  EXPECT_NEAR(r.x, -1, 1e-15);
  EXPECT_NEAR(r.y, 0, 1e-15);
  EXPECT_NEAR(betaFromTheta(0.0), 3 * kPi / 2, 1e-15);  // facing +x
}

TEST(Fsr, DecompositionMatchesPaperTable1) {
  const Pose2 a(1, 2, 0.3), b(1.5, 2.8, 0.1);
  const FsrStep s = decomposeFsr(a, b);
  EXPECT_NEAR(s.forward_m, -0.5 * std::sin(0.3) + 0.8 * std::cos(0.3), 1e-15);
  EXPECT_NEAR(s.side_m, 0.5 * std::cos(0.3) + 0.8 * std::sin(0.3), 1e-15);
  EXPECT_NEAR(s.rot_rad, -0.2, 1e-15);
  // Applying the step to the start pose without noise returns the end pose.
  const Pose2 c = a.compose(s.side_m, s.forward_m, s.rot_rad);
  EXPECT_NEAR(c.x, b.x, 1e-12);
  EXPECT_NEAR(c.y, b.y, 1e-12);
  EXPECT_NEAR(c.beta, b.beta, 1e-12);
}

TEST(Fsr, SmallClockwiseTurnIsSmallNegativeRotation) {
  // The paper's "mod 2π" would make this 2π - 0.01; we wrap to (-π, π].
  const FsrStep s = decomposeFsr(Pose2(0, 0, 0.005), Pose2(0, 0, kTwoPi - 0.005));
  EXPECT_NEAR(s.rot_rad, -0.01, 1e-12);
}

TEST(Fsr, StraightStepMeansAndSpreads) {
  const auto o = testOptions();
  ForwardSidewardRotate m(o);
  const auto v = run(m, Pose2(0, 0, 0), Pose2(0, 0, 0), Pose2(0, 1, 0));
  const Stats s = stats(v, 0.0);
  // side = 0 and rot = 0: x is exact; heading noise only from alpha_rot_for * |for|.
  EXPECT_EQ(s.mx, 0.0);
  EXPECT_EQ(s.sx, 0.0);
  EXPECT_NEAR(s.my, 1.0, meanTol(0.1));
  EXPECT_NEAR(s.sy, 0.1, sdTol(0.1));
  EXPECT_NEAR(s.mb, 0.0, meanTol(0.05));
  EXPECT_NEAR(s.sb, 0.05, sdTol(0.05));
}

TEST(Fsr, TurningStepMeansAndSpreads) {
  const auto o = testOptions();
  ForwardSidewardRotate m(o);
  const Pose2 to = Pose2(0, 0, 0).compose(0, 2.0, 0.5);
  const auto v = run(m, Pose2(0, 0, 0), Pose2(0, 0, 0), to);
  const Stats s = stats(v, 0.5);
  const double sRot = std::hypot(0.15 * 0.5, 0.05 * 2.0);
  EXPECT_EQ(s.sx, 0.0);
  EXPECT_NEAR(s.my, 2.0, meanTol(0.2));
  EXPECT_NEAR(s.sy, 0.2, sdTol(0.2));
  EXPECT_NEAR(s.mb, 0.5, meanTol(sRot));
  EXPECT_NEAR(s.sb, sRot, sdTol(sRot));
}

TEST(Fsr, SidewaysStepMeansAndSpreads) {
  const auto o = testOptions();
  ForwardSidewardRotate m(o);
  const auto v = run(m, Pose2(0, 0, 0), Pose2(0, 0, 0), Pose2(0.5, 0, 0));
  const Stats s = stats(v, 0.0);
  EXPECT_NEAR(s.mx, 0.5, meanTol(0.1));
  EXPECT_NEAR(s.sx, 0.2 * 0.5, sdTol(0.1));
  EXPECT_EQ(s.sy, 0.0);   // no forward motion: no forward noise
  EXPECT_EQ(s.sb, 0.0);   // no rotation and no forward motion: no heading noise
}

TEST(Fsr, StepIsAppliedInTheParticleFrame) {
  // The same odometry step taken from a particle rotated by 90° moves it along -x.
  const auto o = testOptions();
  ForwardSidewardRotate m(o);
  const auto v = run(m, Pose2(3, 4, kPi / 2), Pose2(0, 0, 0), Pose2(0, 1, 0));
  const Stats s = stats(v, kPi / 2);
  EXPECT_NEAR(s.mx, 3 - 1.0, meanTol(0.1));
  EXPECT_NEAR(s.sx, 0.1, sdTol(0.1));
  EXPECT_NEAR(s.my, 4.0, 1e-12);
  EXPECT_NEAR(s.mb, kPi / 2, meanTol(0.05));
}

TEST(Rfr, StraightStepMeansAndSpreads) {
  const auto o = testOptions();
  RotateForwardRotate m(o);
  const auto v = run(m, Pose2(0, 0, 0), Pose2(0, 0, 0), Pose2(0, 1, 0));
  const Stats s = stats(v, 0.0);
  // rot1 = rot2 = 0: each rotation has sigma alpha2 * trans; the heading sums both.
  const double sb = 0.03 * std::sqrt(2.0);
  EXPECT_NEAR(s.mb, 0.0, meanTol(sb));
  EXPECT_NEAR(s.sb, sb, sdTol(sb));
  // y = t cos(r1) with t ~ N(1, 0.08²), r1 ~ N(0, 0.03²): E[y] = exp(-0.03²/2).
  EXPECT_NEAR(s.my, std::exp(-0.03 * 0.03 / 2), meanTol(0.08));
  EXPECT_NEAR(s.sx, 0.03, 0.002);  // x ≈ -t sin(r1) ≈ -r1
}

TEST(Rfr, DecompositionRecomposes) {
  const Pose2 a(1, 2, 0.3), b(0.2, 2.9, 1.4);
  const RfrStep s = decomposeRfr(a, b);
  RotateForwardRotate m(testOptions());
  const Pose2 c = m.apply(a, a, b);
  EXPECT_GE(s.trans_m, 0.0);
  EXPECT_NEAR(c.x, b.x, 1e-12);
  EXPECT_NEAR(c.y, b.y, 1e-12);
  EXPECT_NEAR(c.beta, b.beta, 1e-12);
}

TEST(MotionModels, ZeroMotionGivesZeroNoise) {
  const auto o = testOptions();
  ForwardSidewardRotate fsr(o);
  RotateForwardRotate rfr(o);
  const Pose2 start(1.25, -3.5, 2.0);
  for (const MotionModel* m : {static_cast<const MotionModel*>(&fsr),
                               static_cast<const MotionModel*>(&rfr)}) {
    const auto v = run(*m, start, Pose2(7, 8, 1), Pose2(7, 8, 1), 42, 1000);
    for (const auto& p : v) {
      EXPECT_EQ(p.x, start.x) << m->name();
      EXPECT_EQ(p.y, start.y) << m->name();
      EXPECT_EQ(p.beta, start.beta) << m->name();
    }
  }
}

TEST(MotionModels, TinyBackwardStepHalfTurnNoiseInRfrNotFsr) {
  // The paper's motivation for FSR: -1 mm with zero rotation.
  const auto o = testOptions();
  ForwardSidewardRotate fsr(o);
  RotateForwardRotate rfr(o);
  const Pose2 a(0, 0, 0), b(0, -0.001, 0);
  const RfrStep st = decomposeRfr(a, b);
  EXPECT_NEAR(std::fabs(st.rot1_rad), kPi, 1e-12);  // RFR turns around to drive forward...
  const Stats sf = stats(run(fsr, a, a, b), 0.0);
  const Stats sr = stats(run(rfr, a, a, b), 0.0);
  // ... and adds the noise of two half-turns (rot1 = pi, rot2 = -pi) to the heading:
  const double expected = std::hypot(o.rfr_alpha1 * kPi, o.rfr_alpha2 * 0.001) * std::sqrt(2.0);
  EXPECT_NEAR(sr.sb, expected, sdTol(expected));
  EXPECT_GT(sr.sb, 0.2);
  // FSR: the heading spread is alpha_rot_for * 1 mm.
  EXPECT_NEAR(sf.sb, o.alpha_rot_for * 0.001, sdTol(o.alpha_rot_for * 0.001));
  EXPECT_LT(sf.sb, 1e-4);
  EXPECT_NEAR(sf.my, -0.001, 1e-5);
}

TEST(MotionModels, SameSeedSameSamplesBitForBit) {
  const auto o = testOptions();
  for (const char* name : {"fsr", "rfr"}) {
    MotionOptions oo = o;
    oo.motion_model = name;
    const auto m = makeMotionModel(oo);
    const Pose2 a(0, 0, 0), b(0.3, 0.9, -0.4);
    const auto v1 = run(*m, a, a, b, 7, 5000);
    const auto v2 = run(*m, a, a, b, 7, 5000);
    const auto v3 = run(*m, a, a, b, 8, 5000);
    ASSERT_EQ(v1.size(), v2.size());
    for (std::size_t i = 0; i < v1.size(); ++i) ASSERT_EQ(v1[i], v2[i]) << name << " " << i;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < v1.size(); ++i) differ += (v1[i] != v3[i]);
    EXPECT_GT(differ, 4990u) << name;
  }
}

TEST(MotionModels, HeadingsWrappedToZeroTwoPi) {
  const auto o = testOptions();
  ForwardSidewardRotate m(o);
  const auto v = run(m, Pose2(0, 0, 0.01), Pose2(0, 0, 0), Pose2(0, 0.5, -0.3), 42, 10000);
  for (const auto& p : v) {
    ASSERT_GE(p.beta, 0.0);
    ASSERT_LT(p.beta, kTwoPi);
  }
}

TEST(MotionModels, FactoryRejectsInvalidOptions) {
  MotionOptions o;
  o.alpha_for = -0.1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("alpha_for"), std::string::npos) << why;
  EXPECT_THROW(makeMotionModel(o), Error);
  MotionOptions q;
  q.motion_model = "spline";
  EXPECT_FALSE(q.IsValid(&why));
  EXPECT_NE(why.find("motion_model"), std::string::npos) << why;
}

TEST(Rng, GaussianMomentsAndUniformRange) {
  Rng r(42);
  double m = 0, m2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double g = r.gaussian();
    m += g;
    m2 += g * g;
  }
  m /= n;
  EXPECT_NEAR(m, 0.0, 5.0 / std::sqrt(double(n)));
  EXPECT_NEAR(m2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  for (int i = 0; i < 1000; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_LT(r.below(7), 7u);
  }
}

// ---------------------------------------------------------------- odometry feed (odometry_feed.h)

namespace {

// A two-frame log: odometry (0, 0, 0) at t0 and (1, 2, 0.5) at t0 + gap_s.
std::unique_ptr<MemoryDataset> twoFrames(double t0, double gap_s) {
  auto owned = std::make_unique<MemoryDataset>();
  MemoryDataset& d = *owned;
  d.info_.name = "two-frames";
  Frame a, b;
  a.index = 0;
  a.t = t0;
  b.index = 1;
  b.t = t0 + gap_s;
  b.odometry = Pose2(1.0, 2.0, 0.5);
  d.frames = {a, b};
  d.finalize();
  return owned;
}

struct StepLog {
  std::vector<double> dt;
  std::vector<Pose2> target;
};

std::size_t feedSteps(const OdometryFeed& feed, double from, double to, StepLog* log) {
  OdometryCursor c;
  feed.start(&c, from);
  const std::size_t n = feed.propagate(&c, to, nullptr,
                                       [&](const Pose2&, const Pose2& target, double dt) {
                                         log->dt.push_back(dt);
                                         log->target.push_back(target);
                                       });
  EXPECT_EQ(c.t, to);
  return n;
}

}  // namespace

TEST(OdometryFeed, StepsOfStepMaxBelowTheCap) {
  const auto d = twoFrames(100.0, 1.1);
  const OdometryFeed feed(*d, {0.0, 0.25, 1.0, 1.0}, "test_step");
  StepLog log;
  EXPECT_EQ(feedSteps(feed, 100.0, 101.1, &log), 5u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(log.dt[k], 0.25) << k;
  EXPECT_NEAR(log.dt[4], 0.1, 1e-9);
  // The last target is the odometry at the end (scale 1, no correction).
  EXPECT_NEAR(log.target.back().x, 1.0, 1e-9);
  EXPECT_NEAR(log.target.back().y, 2.0, 1e-9);
  // Nothing to do backwards or in place.
  EXPECT_EQ(feedSteps(feed, 101.0, 101.0, &log), 0u);
}

TEST(OdometryFeed, LongGapRunsInBoundedSteps) {
  // 10^5 s at 0.25 s would be 4 x 10^5 steps; the feed makes at most kMaxSteps + 1.
  const auto d = twoFrames(1.7e9, 1e5);
  const OdometryFeed feed(*d, {0.0, 0.25, 1.0, 1.0}, "test_step");
  StepLog log;
  const std::size_t n = feedSteps(feed, 1.7e9, 1.7e9 + 1e5, &log);
  EXPECT_GE(n, OdometryFeed::kMaxSteps);
  EXPECT_LE(n, OdometryFeed::kMaxSteps + 1);
  double sum = 0.0;
  for (double dt : log.dt) sum += dt;
  EXPECT_NEAR(sum, 1e5, 1e-3);
  EXPECT_NEAR(log.target.back().x, 1.0, 1e-9);
}

TEST(OdometryFeed, NanosecondStampsAreRefusedWithTheFrame) {
  // ROS stamps in nanoseconds: 1.7e18 + 0.25 == 1.7e18 in double precision.
  const auto d = twoFrames(1.7e18, 1e8);
  try {
    OdometryFeed feed(*d, {0.0, 0.25, 1.0, 1.0}, "test_step");
    FAIL() << "accepted stamps of 1.7e18 s";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("two-frames: frame 1"), std::string::npos) << m;
    EXPECT_NE(m.find("nanoseconds"), std::string::npos) << m;
    EXPECT_NE(m.find("test_step"), std::string::npos) << m;
  }
  // Seconds since 1970 are fine, at the smallest step allowed too.
  EXPECT_NO_THROW(OdometryFeed(*twoFrames(1.7e9, 1.0), {0.0, 0.001, 1.0, 1.0}, "test_step"));
}

TEST(OdometryFeed, NonFiniteStampsAreRefused) {
  EXPECT_THROW(OdometryFeed(*twoFrames(std::nan(""), 1.0), {}, "test_step"), Error);
  const auto d = twoFrames(0.0, 1.0);
  const OdometryFeed feed(*d, {}, "test_step");
  OdometryCursor c;
  feed.start(&c, 0.0);
  const auto none = [](const Pose2&, const Pose2&, double) {};
  EXPECT_THROW(feed.propagate(&c, std::numeric_limits<double>::infinity(), nullptr, none), Error);
  EXPECT_THROW(feed.propagate(&c, std::nan(""), nullptr, none), Error);
}
