// Evaluation: ATE and RPE on trajectories with known errors, the SE(2) alignment, time
// association, TUM and KITTI files (round trips and bad input), and the eval command.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/rng.h"
#include "test_support.h"

using namespace monoscope;

namespace {

std::vector<TimedPose> curve(std::size_t n = 400, double dt = 0.1) {
  std::vector<TimedPose> v;
  for (std::size_t k = 0; k < n; ++k) {
    const double s = 0.02 * static_cast<double>(k);
    const double x = 3 * std::cos(s), y = 2 * std::sin(2 * s);
    const double dx = -3 * std::sin(s), dy = 4 * std::cos(2 * s);
    v.push_back({dt * static_cast<double>(k), Pose2(x, y, wrapTwoPi(std::atan2(-dx, dy)))});
  }
  return v;
}

void write(const std::string& p, const std::string& text) { std::ofstream(p) << text; }

}  // namespace

TEST(Evaluation, IdenticalTrajectoriesHaveNoError) {
  const auto g = curve();
  const auto r = evaluateTrajectory(g, g);
  EXPECT_EQ(r.matched, g.size());
  EXPECT_NEAR(r.ate_m.rmse, 0, 1e-12);
  EXPECT_NEAR(r.ate_aligned_m.rmse, 0, 1e-9);
  EXPECT_NEAR(r.rpe_trans_m_per_m.rmse, 0, 1e-12);
  EXPECT_NEAR(r.rpe_rot_rad_per_m.rmse, 0, 1e-12);
  EXPECT_GT(r.rpe_segments, 100u);
}

TEST(Evaluation, RigidMotionIsRemovedByTheAlignment) {
  const auto g = curve();
  std::vector<TimedPose> e;
  // est = T^-1(gt) with T = rotation 0.4, translation (1, -2): alignment must find T.
  const double r = 0.4;
  const Eigen::Vector2d t(1.0, -2.0);
  for (const auto& p : g) {
    const double x = p.pose.x - t.x(), y = p.pose.y - t.y();
    e.push_back({p.t, Pose2(std::cos(r) * x + std::sin(r) * y, -std::sin(r) * x + std::cos(r) * y,
                            wrapTwoPi(p.pose.beta - r))});
  }
  const auto res = evaluateTrajectory(g, e);
  EXPECT_GT(res.ate_m.rmse, 1.0);
  EXPECT_NEAR(res.ate_aligned_m.rmse, 0, 1e-9);
  EXPECT_NEAR(res.heading_aligned_rad.max, 0, 1e-9);
  EXPECT_NEAR(res.align_rotation_rad, r, 1e-9);
  EXPECT_NEAR(res.align_translation_m.x(), t.x(), 1e-9);
  EXPECT_NEAR(res.align_translation_m.y(), t.y(), 1e-9);
  EXPECT_NEAR(res.rpe_trans_m_per_m.rmse, 0, 1e-9);  // relative motion is unchanged
}

TEST(Evaluation, KnownErrors) {
  // A straight line along +y (beta = 0) at 1 m per sample.
  std::vector<TimedPose> g, offset, scaled;
  for (int k = 0; k < 50; ++k) {
    g.push_back({1.0 * k, Pose2(0, k, 0)});
    offset.push_back({1.0 * k, Pose2(0.1, k, 0)});   // 0.1 m sideways everywhere
    scaled.push_back({1.0 * k, Pose2(0, 1.1 * k, 0)});  // odometry 10 % long
  }
  const auto a = evaluateTrajectory(g, offset);
  EXPECT_NEAR(a.ate_m.rmse, 0.1, 1e-12);
  EXPECT_NEAR(a.ate_m.median, 0.1, 1e-12);
  EXPECT_NEAR(a.ate_aligned_m.rmse, 0.0, 1e-9);
  EXPECT_NEAR(a.rpe_trans_m_per_m.max, 0.0, 1e-12);
  EvaluationOptions o;
  o.eval_rpe_delta_m = 5.0;
  const auto b = evaluateTrajectory(g, scaled, o);
  EXPECT_NEAR(b.rpe_trans_m_per_m.rmse, 0.1, 1e-12);
  EXPECT_NEAR(b.rpe_trans_m_per_m.mean, 0.1, 1e-12);
  EXPECT_EQ(b.rpe_segments, 45u);
  EXPECT_NEAR(b.rpe_rot_rad_per_m.max, 0.0, 1e-12);
  // ATE of the scaled line: |0.1 k| over k = 0..49.
  double s = 0;
  for (int k = 0; k < 50; ++k) s += 0.01 * k * k;
  EXPECT_NEAR(b.ate_m.rmse, std::sqrt(s / 50), 1e-12);
  EXPECT_NEAR(b.ate_m.max, 4.9, 1e-12);
  // A heading error of 0.05 rad per metre shows in the rotational RPE.
  std::vector<TimedPose> turning;
  for (int k = 0; k < 50; ++k) turning.push_back({1.0 * k, Pose2(0, k, wrapTwoPi(0.05 * k))});
  const auto c = evaluateTrajectory(g, turning);
  EXPECT_NEAR(c.rpe_rot_rad_per_m.mean, 0.05, 1e-12);
}

TEST(Evaluation, TimeAssociation) {
  const auto g = curve(100, 0.1);
  std::vector<TimedPose> e;
  for (int k = 0; k < 40; ++k) {
    const double t = 0.05 + 0.2 * k;  // between ground-truth samples
    e.push_back({t, g[static_cast<std::size_t>(std::lround(t / 0.1 - 0.5))].pose});
  }
  e.push_back({100.0, Pose2()});  // far outside: not paired
  const auto pairs = associate(g, e);
  ASSERT_EQ(pairs.size(), 40u);
  // The ground truth is interpolated at the estimate's time.
  const Pose2& a = g[0].pose;
  const Pose2& b = g[1].pose;
  EXPECT_NEAR(pairs[0].gt.x, 0.5 * (a.x + b.x), 1e-12);
  EvaluationOptions noInterp;
  noInterp.eval_interpolate = false;
  noInterp.eval_max_time_diff_s = 0.02;
  EXPECT_EQ(associate(g, e, noInterp).size(), 0u);  // 0.05 s from the nearest sample
  noInterp.eval_max_time_diff_s = 0.06;
  EXPECT_EQ(associate(g, e, noInterp).size(), 40u);
  EXPECT_THROW(evaluateTrajectory(g, {{500.0, Pose2()}, {501.0, Pose2()}}), Error);
  EXPECT_THROW(associate({{1.0, Pose2()}, {0.5, Pose2()}}, e), Error);  // unsorted ground truth
}

TEST(Evaluation, TumAndKittiFilesRoundTrip) {
  const std::string dir = test::tempDir("eval-files");
  const auto g = curve(50);
  writeTumTrajectory(dir + "/t.tum", g);
  writeKittiTrajectory(dir + "/t.kitti", g);
  const auto a = readTrajectory(dir + "/t.tum");
  const auto b = readTrajectory(dir + "/t.kitti");
  ASSERT_EQ(a.size(), g.size());
  ASSERT_EQ(b.size(), g.size());
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_NEAR(a[k].t, g[k].t, 1e-9);
    EXPECT_NEAR(a[k].pose.x, g[k].pose.x, 1e-8);
    EXPECT_NEAR(wrapPi(a[k].pose.beta - g[k].pose.beta), 0, 1e-9);
    EXPECT_NEAR(b[k].t, static_cast<double>(k), 0);
    EXPECT_NEAR(b[k].pose.y, g[k].pose.y, 1e-8);
    EXPECT_NEAR(wrapPi(b[k].pose.beta - g[k].pose.beta), 0, 1e-9);
  }
  // TUM's convention: beta = 0 (facing +y) is a yaw of +90 degrees about z.
  writeTumTrajectory(dir + "/one.tum", {{1.0, Pose2(1, 2, 0)}});
  const std::string line = test::readFile(dir + "/one.tum");
  EXPECT_NE(line.find("1.000000000 1 2 0 0 0 0.707106781187 0.707106781187"), std::string::npos) << line;
}

TEST(Evaluation, BadTrajectoryFiles) {
  const std::string dir = test::tempDir("eval-bad");
  auto expectError = [&](const std::string& text, const std::string& needle) {
    write(dir + "/x.txt", text);
    test::expectError([&] { readTrajectory(dir + "/x.txt"); }, needle);
  };
  expectError("0 1 2 0\n1 1 2\n", "x.txt:2");
  expectError("0 1 2 0 0 0 0 1\n1 1 nan 0 0 0 0 1\n", "x.txt:2: value is NaN");
  expectError("1 1 2 0 0 0 0 1\n0 1 2 0 0 0 0 1\n", "x.txt:2: non-monotonic");
  expectError("0 1 2 0 0 0 0 1\n1 1 2 0\n", "x.txt:2: 4 fields, but line 1 has 8");
  expectError("0 1 2 0 0 0 0 2\n", "x.txt:1: quaternion");
  expectError("0 1 2 0 0 0 0 1\n1 1 2 0 0 0", "x.txt:2: truncated");
  expectError("# nothing\n", "no poses");
}

TEST(Evaluation, CliEval) {
  const std::string dir = test::tempDir("eval-cli");
  const auto g = curve(200);
  std::vector<TimedPose> e;
  for (const auto& p : g) e.push_back({p.t, Pose2(p.pose.x + 0.3, p.pose.y, p.pose.beta)});
  writeTumTrajectory(dir + "/gt.tum", g);
  writeTumTrajectory(dir + "/est.tum", e);
  const auto r = test::runCommand(test::cliPath() + " eval --gt " + dir + "/gt.tum --est " + dir +
                                  "/est.tum --json --kitti-out " + dir + "/est.kitti");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("\"ate_m\": {\"rmse\": 0.3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"matched\": 200"), std::string::npos) << r.out;
  EXPECT_EQ(readTrajectory(dir + "/est.kitti").size(), 200u);
  const auto bad = test::runCommand(test::cliPath() + " eval --gt " + dir + "/missing --est " + dir + "/est.tum");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("missing"), std::string::npos) << bad.err;
}
