// Frame-to-frame matching scored against epipolar truth (sequence_matching.h): the fundamental
// matrix and Sampson distance on known geometry, the depth-prior prediction (from odometry,
// covering the true position of a point at any depth of the prior), and match-sequence on
// the KITTI excerpt (skipped where absent).
#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "monoscope/dataset.h"
#include "monoscope/sequence_matching.h"
#include "test_support.h"

using namespace monoscope;

namespace {
PinholeCamera kittiCamera() {
  PinholeCamera c;
  c.width = 1226;
  c.height = 370;
  c.fx = c.fy = 707.0912;
  c.cx = 601.8873;
  c.cy = 183.1104;
  return c;
}

Eigen::Vector2d project(const PinholeCamera& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& ctr,
                        const Eigen::Vector3d& pw) {
  const Eigen::Vector3d pc = R.transpose() * (pw - ctr);
  return {c.fx * pc.x() / pc.z() + c.cx, c.fy * pc.y() / pc.z() + c.cy};
}
}  // namespace

TEST(EpipolarTruth, SampsonDistanceIsZeroForTrueCorrespondencesAndGrowsOffTheLine) {
  const PinholeCamera cam = kittiCamera();
  const Eigen::Matrix3d Ra = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d ca(0, 0, 0);
  const Eigen::Matrix3d Rb = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d cb(0.1, -0.02, 1.2);
  const Eigen::Matrix3d F = fundamentalMatrix(cam, Ra, ca, Rb, cb);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(3, 1, 10), Eigen::Vector3d(-5, -1, 30),
                                   Eigen::Vector3d(0.5, 1.6, 6)}) {
    const Eigen::Vector2d xa = project(cam, Ra, ca, p), xb = project(cam, Rb, cb, p);
    EXPECT_LT(sampsonDistancePx(F, xa, xb), 1e-6);
    // Moved 5 px across the epipolar line: the Sampson distance is about 5 px (first order).
    const Eigen::Vector3d l = F * Eigen::Vector3d(xa.x(), xa.y(), 1);
    const Eigen::Vector2d n = Eigen::Vector2d(l.x(), l.y()).normalized();
    EXPECT_NEAR(sampsonDistancePx(F, xa, xb + 5 * n), 5.0 / std::sqrt(2.0), 1.5);
    EXPECT_GT(sampsonDistancePx(F, xa, xb + 5 * n), 2.0);
  }
}

TEST(DepthPriorPrediction, CoversAPointAtAnyDepthOfThePrior) {
  const PinholeCamera cam = kittiCamera();
  CameraMount mount;
  mount.height_m = 1.65;
  MotionOptions mo;
  const auto model = makeMotionModel(mo);
  const Pose2 a(0, 0, 0), b(0.02, 1.2, 0.01);
  SequenceMatchOptions o;
  ImageFeatures fa, fb;
  const double depths[] = {6.0, 10.0, 30.0, 90.0};
  std::vector<Eigen::Vector2d> truth;
  for (double d : depths) {
    // A point d metres ahead, 1 m left, 0.5 m up: its pixel in a, its pixel in b.
    const Eigen::Vector3d pw(-1.0, d, 2.15);
    Eigen::Vector2d ua, ub;
    ASSERT_TRUE(projectWorldPoint(cam, mount, a, pw, &ua));
    ASSERT_TRUE(projectWorldPoint(cam, mount, b, pw, &ub));
    fa.keypoints.emplace_back(cv::Point2f(static_cast<float>(ua.x()), static_cast<float>(ua.y())), 10.f);
    fb.keypoints.emplace_back(cv::Point2f(static_cast<float>(ub.x()), static_cast<float>(ub.y())), 10.f);
    truth.push_back(ub);
  }
  fa.descriptors = cv::Mat::zeros(4, 64, CV_32F);
  fb.descriptors = cv::Mat::zeros(4, 64, CV_32F);
  Rng rng(5);
  const PredictedPair pp = predictNextFrame(fa, fb, cam, mount, a, b, *model, o, rng);
  ASSERT_EQ(pp.landmark_index.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d e = truth[k] - pp.input.predicted_px[k];
    const double m2 = e.dot(pp.input.innovation_cov_px2[k].inverse() * e);
    EXPECT_LT(m2, 9.21) << "depth " << depths[k] << " m";  // inside the hungarian's default gate
  }
}

TEST(MatchSequence, KittiExcerptEveryMatcherScored) {
  MONOSCOPE_REQUIRE_SHARED_DATA("kitti/dataset/sequences/90");
  const std::string seq = test::sharedDataDir() + "/kitti/dataset/sequences/90";
  const auto r = test::runCommand("'" + test::cliPath() + "' match-sequence --dataset '" + seq +
                                  "' --json --pairs 2 --features 300 --set "
                                  "data_odometry_from_truth=true");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("\"matchers\""), std::string::npos);
  for (const char* m : {"hungarian", "hungarian-desc", "nn", "ratio", "mutual"})
    EXPECT_NE(r.out.find(std::string("\"matcher\": \"") + m + "\""), std::string::npos) << m;
  EXPECT_NE(r.out.find("\"gated\": false"), std::string::npos);
  EXPECT_NE(r.out.find("\"odometry_synthetic\": true"), std::string::npos);
  EXPECT_NE(r.out.find("\"pairs\": 2"), std::string::npos);
  // Without the synthetic odometry there is none to predict from: an error naming the flag.
  const auto e = test::runCommand("'" + test::cliPath() + "' match-sequence --dataset '" + seq + "'");
  EXPECT_EQ(e.exitCode, 1);
  EXPECT_NE(e.err.find("data_odometry_from_truth"), std::string::npos) << e.err;
}
