// Camera: projection against OpenCV's cv::projectPoints, Jacobians against central
// differences, unprojection as the inverse of projection, the mount's geometry, the bearing
// sensor, and OpenCV calibration files.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "monoscope/camera.h"
#include "monoscope/error.h"
#include "monoscope/rng.h"
#include "test_support.h"

using namespace monoscope;

namespace {

PinholeCamera distortedCamera() {
  // The left camera of OpenCV's sample calibration (left_intrinsics.yml), rounded.
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.fx = 535.9;
  c.fy = 536.2;
  c.cx = 342.3;
  c.cy = 235.6;
  c.k1 = -0.266;
  c.k2 = -0.0386;
  c.p1 = 0.00178;
  c.p2 = -0.00028;
  c.k3 = 0.238;
  return c;
}

CameraMount tiltedMount() {
  CameraMount m;
  m.height_m = 0.42;
  m.pitch_rad = -0.17;
  m.yaw_rad = 0.23;
  m.forward_m = 0.11;
  return m;
}

}  // namespace

TEST(Camera, ProjectionMatchesOpenCv) {
  const PinholeCamera c = distortedCamera();
  Rng rng(7);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i)
    pts.emplace_back(rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(1.5, 6.0));
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(c.cameraMatrix()),
                    c.distortionCoefficients(), ref);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(c.project({pts[i].x, pts[i].y, pts[i].z}, &uv));
    EXPECT_NEAR(uv.x(), ref[i].x, 1e-9);
    EXPECT_NEAR(uv.y(), ref[i].y, 1e-9);
  }
  Eigen::Vector2d uv(-1, -1);
  EXPECT_FALSE(c.project({0.1, 0.1, -1.0}, &uv));
  EXPECT_FALSE(c.project({0.1, 0.1, 0.0}, &uv));
  EXPECT_EQ(uv, Eigen::Vector2d(-1, -1));
}

TEST(Camera, ProjectionJacobianMatchesNumerical) {
  const PinholeCamera c = distortedCamera();
  Rng rng(11);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(rng.uniform(-1.5, 1.5), rng.uniform(-1, 1), rng.uniform(1.5, 6));
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(c.project(p, &uv, &J));
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d a = p, b = p;
      a[k] += h;
      b[k] -= h;
      Eigen::Vector2d ua, ub;
      c.project(a, &ua);
      c.project(b, &ub);
      const Eigen::Vector2d num = (ua - ub) / (2 * h);
      EXPECT_NEAR(J(0, k), num.x(), 1e-4 * (1 + std::fabs(num.x())));
      EXPECT_NEAR(J(1, k), num.y(), 1e-4 * (1 + std::fabs(num.y())));
    }
  }
}

TEST(Camera, PoseAndPointJacobiansThroughTheMountMatchNumerical) {
  const PinholeCamera c = distortedCamera();
  const CameraMount m = tiltedMount();
  Rng rng(13);
  int tested = 0;
  for (int i = 0; i < 400 && tested < 100; ++i) {
    const Pose2 r(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, kTwoPi));
    // A point 2..6 m ahead, somewhat to the side, at some height.
    const double d = rng.uniform(2, 6), side = rng.uniform(-1.5, 1.5);
    const Eigen::Vector3d pw(r.x - d * std::sin(r.beta + m.yaw_rad) + side * std::cos(r.beta),
                             r.y + d * std::cos(r.beta + m.yaw_rad) + side * std::sin(r.beta),
                             rng.uniform(0, 1.5));
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> Jp, Jw;
    if (!projectWorldPoint(c, m, r, pw, &uv, &Jp, &Jw)) continue;
    if (!c.inImage(uv)) continue;
    ++tested;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Pose2 a = r, b = r;
      double* pa = k == 0 ? &a.x : k == 1 ? &a.y : &a.beta;
      double* pb = k == 0 ? &b.x : k == 1 ? &b.y : &b.beta;
      *pa += h;
      *pb -= h;
      Eigen::Vector2d ua, ub;
      ASSERT_TRUE(projectWorldPoint(c, m, a, pw, &ua));
      ASSERT_TRUE(projectWorldPoint(c, m, b, pw, &ub));
      const Eigen::Vector2d num = (ua - ub) / (2 * h);
      EXPECT_NEAR(Jp(0, k), num.x(), 1e-4 * (1 + std::fabs(num.x())));
      EXPECT_NEAR(Jp(1, k), num.y(), 1e-4 * (1 + std::fabs(num.y())));

      Eigen::Vector3d wa = pw, wb = pw;
      wa[k] += h;
      wb[k] -= h;
      ASSERT_TRUE(projectWorldPoint(c, m, r, wa, &ua));
      ASSERT_TRUE(projectWorldPoint(c, m, r, wb, &ub));
      const Eigen::Vector2d numw = (ua - ub) / (2 * h);
      EXPECT_NEAR(Jw(0, k), numw.x(), 1e-4 * (1 + std::fabs(numw.x())));
      EXPECT_NEAR(Jw(1, k), numw.y(), 1e-4 * (1 + std::fabs(numw.y())));
    }
  }
  EXPECT_EQ(tested, 100);
}

TEST(Camera, UnprojectInvertsProject) {
  const PinholeCamera c = distortedCamera();
  for (int v = 0; v < c.height; v += 24)
    for (int u = 0; u < c.width; u += 32) {
      const Eigen::Vector2d uv(u, v);
      const Eigen::Vector3d ray = c.unproject(uv);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      ASSERT_GT(ray.z(), 0);
      Eigen::Vector2d back;
      ASSERT_TRUE(c.project(ray * 3.0, &back));
      EXPECT_NEAR(back.x(), u, 1e-6);
      EXPECT_NEAR(back.y(), v, 1e-6);
    }
  // Agrees with OpenCV's undistortPoints at the corner (strongest distortion).
  std::vector<cv::Point2d> in{{0, 0}, {639, 479}}, out;
  cv::undistortPoints(in, out, cv::Mat(c.cameraMatrix()), c.distortionCoefficients(),
                      cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d ray = c.unproject({in[i].x, in[i].y});
    EXPECT_NEAR(ray.x() / ray.z(), out[i].x, 1e-4);
    EXPECT_NEAR(ray.y() / ray.z(), out[i].y, 1e-4);
  }
}

TEST(Camera, MountGeometry) {
  PinholeCamera c = PinholeCamera::fromFov(640, 480, deg2rad(90));
  CameraMount m;
  m.height_m = 0.5;
  // Robot at the origin facing +y: a point 3 m ahead at camera height is the image centre.
  Eigen::Vector2d uv;
  ASSERT_TRUE(projectWorldPoint(c, m, Pose2(0, 0, 0), {0, 3, 0.5}, &uv));
  EXPECT_NEAR(uv.x(), c.cx, 1e-9);
  EXPECT_NEAR(uv.y(), c.cy, 1e-9);
  // A point to the right (+x) is right in the image, a higher point is up.
  ASSERT_TRUE(projectWorldPoint(c, m, Pose2(0, 0, 0), {1, 3, 1.0}, &uv));
  EXPECT_GT(uv.x(), c.cx);
  EXPECT_LT(uv.y(), c.cy);
  // Facing -x (beta = pi/2), the point at (-3, 0) is ahead.
  ASSERT_TRUE(projectWorldPoint(c, m, Pose2(0, 0, kPi / 2), {-3, 0, 0.5}, &uv));
  EXPECT_NEAR(uv.x(), c.cx, 1e-9);
  // Yaw offset: the camera looks 0.3 rad to the left.
  m.yaw_rad = 0.3;
  ASSERT_TRUE(projectWorldPoint(c, m, Pose2(0, 0, 0), {-3 * std::sin(0.3), 3 * std::cos(0.3), 0.5},
                                &uv));
  EXPECT_NEAR(uv.x(), c.cx, 1e-9);
  // Pitch down: the point at floor level ahead appears at the centre.
  m.yaw_rad = 0;
  m.pitch_rad = -std::atan2(0.5, 2.0);
  ASSERT_TRUE(projectWorldPoint(c, m, Pose2(0, 0, 0), {0, 2, 0}, &uv));
  EXPECT_NEAR(uv.y(), c.cy, 1e-9);
  // Forward offset moves the centre ahead.
  m.forward_m = 0.2;
  const Eigen::Vector3d ctr = m.centre(Pose2(1, 1, kPi / 2));
  EXPECT_NEAR(ctr.x(), 0.8, 1e-12);
  EXPECT_NEAR(ctr.y(), 1.0, 1e-12);
  EXPECT_NEAR(ctr.z(), 0.5, 1e-12);
  // pixelBearing: image centre is the yaw offset; right of centre is negative (clockwise).
  CameraMount m2;
  m2.yaw_rad = 0.25;
  EXPECT_NEAR(pixelBearing(c, m2, {c.cx, c.cy}), 0.25, 1e-12);
  EXPECT_NEAR(pixelBearing(c, m2, {c.cx + c.fx, c.cy}), 0.25 - kPi / 4, 1e-12);
}

TEST(BearingSensor, SignConventionAndJacobians) {
  BearingSensor s;
  // Facing +y, a landmark to the left (-x) has a positive bearing.
  EXPECT_NEAR(s.bearing(Pose2(0, 0, 0), {-1, 1}), kPi / 4, 1e-12);
  EXPECT_NEAR(s.bearing(Pose2(0, 0, 0), {1, 1}), -kPi / 4, 1e-12);
  EXPECT_TRUE(s.inView(0.59));
  EXPECT_FALSE(s.inView(-0.61));
  s.forward_m = 0.07;
  s.yaw_rad = -0.1;
  Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    const Pose2 r(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0, kTwoPi));
    const Eigen::Vector2d p(rng.uniform(-5, 5), rng.uniform(-5, 5));
    Eigen::RowVector3d Jp;
    Eigen::RowVector2d Jw;
    const double b = s.bearing(r, p, &Jp, &Jw);
    if ((p - s.position(r)).norm() < 0.3 || std::fabs(b) > 3.0) continue;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Pose2 a = r, c = r;
      (k == 0 ? a.x : k == 1 ? a.y : a.beta) += h;
      (k == 0 ? c.x : k == 1 ? c.y : c.beta) -= h;
      const double num = wrapPi(s.bearing(a, p) - s.bearing(c, p)) / (2 * h);
      EXPECT_NEAR(Jp(k), num, 1e-5 * (1 + std::fabs(num)));
    }
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d a = p, c = p;
      a[k] += h;
      c[k] -= h;
      const double num = wrapPi(s.bearing(r, a) - s.bearing(r, c)) / (2 * h);
      EXPECT_NEAR(Jw(k), num, 1e-5 * (1 + std::fabs(num)));
    }
  }
}

TEST(Camera, ReadsOpenCvCalibrationYaml) {
  const std::string sample = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";
  if (!std::filesystem::exists(sample)) GTEST_SKIP() << sample << " not installed (opencv-doc)";
  const PinholeCamera c = PinholeCamera::readOpenCvCalibration(sample);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_NEAR(c.fx, 535.91573396163199, 1e-9);
  EXPECT_NEAR(c.cx, 342.28315473308373, 1e-9);
  EXPECT_NEAR(c.cy, 235.57082909788173, 1e-9);
  EXPECT_NEAR(c.k1, -0.26637260909660682, 1e-12);
  EXPECT_NEAR(c.p1, 1.7831947042852964e-03, 1e-12);
  EXPECT_NEAR(c.k3, 0.23839153080878486, 1e-12);
}

TEST(Camera, CalibrationRoundTripAndErrors) {
  const std::string dir = test::tempDir("camera");
  const PinholeCamera c = distortedCamera();
  c.writeOpenCvCalibration(dir + "/cam.yml");
  EXPECT_EQ(PinholeCamera::readOpenCvCalibration(dir + "/cam.yml"), c);

  auto expectError = [&](const std::string& text, const std::string& needle) {
    const std::string p = dir + "/bad.yml";
    std::ofstream(p) << text;
    try {
      PinholeCamera::readOpenCvCalibration(p);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    }
  };
  expectError("%YAML:1.0\nimage_width: 640\nimage_height: 480\n", "camera_matrix");
  expectError("%YAML:1.0\nimage_height: 480\n", "image_width");
  expectError("%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
              "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
              "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n"
              "   data: [ 0.1, 0.2, 0.3 ]\n",
              "distortion_coefficients");
  expectError("%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
              "   rows: 3\n   cols: 3\n   dt: d\n   data: [ -500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
              "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
              "   data: [ 0., 0., 0., 0., 0. ]\n",
              "focal");
  expectError("this is not yaml: [", "");
  EXPECT_THROW(PinholeCamera::readOpenCvCalibration(dir + "/missing.yml"), Error);
}
