// The KITTI odometry reader: a synthetic sequence written into a temp dir (general KITTI, with
// P2/P3/Tr lines), the planar-pose projection and its sign, data_odometry_from_truth, bad input
// (missing images, calib without P0, poses not matching the frames, malformed numbers), and the
// 51-frame excerpt in shared data (skipped where absent).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/params.h"
#include "reader_test_util.h"
#include "test_support.h"

using namespace monoscope;
namespace fs = std::filesystem;

namespace {

const char* kCalib =
    "P0: 7.070912e+02 0 6.018873e+02 0 0 7.070912e+02 1.831104e+02 0 0 0 1 0\n"
    "P1: 7.070912e+02 0 6.018873e+02 -3.798145e+02 0 7.070912e+02 1.831104e+02 0 0 0 1 0\n"
    "P2: 7.070912e+02 0 6.018873e+02 4.688783e+01 0 7.070912e+02 1.831104e+02 1.178601e-01 0 0 1 "
    "6.203223e-03\n"
    "P3: 7.070912e+02 0 6.018873e+02 -3.334597e+02 0 7.070912e+02 1.831104e+02 1.930130e+00 0 0 "
    "1 3.318498e-03\n"
    "Tr: 4.276802e-04 -9.999672e-01 -8.084491e-03 -1.198459e-02 -7.210626e-03 8.081198e-03 "
    "-9.999413e-01 -5.403984e-02 9.999738e-01 4.859485e-04 -7.206933e-03 -2.921968e-01\n";

// A KITTI layout root/sequences/07 with n frames; the camera drives forward 1 m per frame and
// turns left (counter-clockwise seen from above) by 0.02 rad per frame.
std::string kittiSequence(const std::string& tag, int n, bool poses = true) {
  const std::string root = test::tempDir(tag);
  const std::string seq = root + "/sequences/07";
  test::writeText(seq + "/calib.txt", kCalib);
  std::string times, pose;
  double x = 0, z = 0, yaw = 0;  // yaw: rotation about the camera's -y (up), left positive
  for (int k = 0; k < n; ++k) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "%.6e\n", 0.1 * k);
    times += buf;
    // Left turn: the optical axis (0,0,1) turns towards -x: R = rot_y(-yaw).
    const double c = std::cos(yaw), s = std::sin(yaw);
    std::snprintf(buf, sizeof buf, "%.9e 0 %.9e %.9e 0 1 0 -0.01 %.9e 0 %.9e %.9e\n", c, -s, x,
                  s, c, z);
    pose += buf;
    cv::Mat img(37, 61, CV_8UC1, cv::Scalar(10 + k));
    char name[64];
    std::snprintf(name, sizeof name, "/image_0/%06d.png", k);
    fs::create_directories(seq + "/image_0");
    EXPECT_TRUE(cv::imwrite(seq + name, img));
    x += -std::sin(yaw) * 1.0;
    z += std::cos(yaw) * 1.0;
    yaw += 0.02;
  }
  test::writeText(seq + "/times.txt", times);
  if (poses) test::writeText(root + "/poses/07.txt", pose);
  return seq;
}

DatasetOptions fromTruth() {
  DatasetOptions o;
  o.data_odometry_from_truth = true;
  return o;
}

}  // namespace

TEST(KittiOdometry, FactoryDetectsTheSequenceFolder) {
  const std::string seq = kittiSequence("kitti_detect", 4);
  EXPECT_EQ(detectDatasetFormat(seq), "kitti");
  EXPECT_EQ(detectDatasetFormat(seq + "/"), "kitti");
  const auto d = openDataset(seq, fromTruth());
  EXPECT_EQ(d->info().format, "kitti");
  EXPECT_EQ(d->size(), 4u);
}

TEST(KittiOdometry, CameraFromP0AndImageSize) {
  const auto d = readKittiOdometry(kittiSequence("kitti_cam", 3), fromTruth());
  ASSERT_TRUE(d->camera());
  const PinholeCamera& c = *d->camera();
  test::expectIntrinsics(c, 61, 37, 707.0912, 707.0912, 601.8873, 183.1104);
  EXPECT_FALSE(c.hasDistortion());
  EXPECT_DOUBLE_EQ(d->mount().height_m, 1.65);
  EXPECT_EQ(d->mount().yaw_rad, 0.0);
  EXPECT_EQ(d->frame(2).t, 0.2);
  EXPECT_TRUE(d->frame(2).hasImage());
}

TEST(KittiOdometry, MountFromParameters) {
  DatasetOptions o = fromTruth();
  o.data_camera_height_m = 1.2;
  o.data_camera_pitch_rad = -0.05;
  const auto d = readKittiOdometry(kittiSequence("kitti_mount", 3), o);
  EXPECT_DOUBLE_EQ(d->mount().height_m, 1.2);
  EXPECT_DOUBLE_EQ(d->mount().pitch_rad, -0.05);
}

// x = t_x, y = t_z; a left turn of the car is a counter-clockwise (positive) beta, and the
// planar heading matches the direction of travel (beta = 0 faces +y, moving along
// (-sin beta, cos beta)).
TEST(KittiOdometry, PlanarPoseProjectionAndHeadingSign) {
  const auto d = readKittiOdometry(kittiSequence("kitti_pose", 10), fromTruth());
  ASSERT_TRUE(d->frame(0).ground_truth);
  EXPECT_NEAR(d->frame(0).ground_truth->beta, 0.0, 1e-12);
  for (std::size_t k = 1; k < d->size(); ++k) {
    const Pose2 g = *d->frame(k).ground_truth;
    EXPECT_NEAR(wrapPi(g.beta), 0.02 * static_cast<double>(k), 1e-9);
    const Pose2 p = *d->frame(k - 1).ground_truth;
    // The step was taken along the previous frame's heading.
    EXPECT_NEAR(g.x - p.x, -std::sin(p.beta), 1e-9);
    EXPECT_NEAR(g.y - p.y, std::cos(p.beta), 1e-9);
  }
  EXPECT_LT(d->frame(9).ground_truth->x, 0.0);  // turned left: drifted to -x
  EXPECT_EQ(d->groundTruthTrack().size(), 10u);
}

TEST(KittiOdometry, NoOdometryIsAnErrorNamingTheParameter) {
  const std::string seq = kittiSequence("kitti_noodo", 3);
  test::expectErrorWith([&] { readKittiOdometry(seq); }, {"data_odometry_from_truth", "07"});
}

TEST(KittiOdometry, OdometryFromTruthIsSyntheticSeededAndBiased) {
  const std::string seq = kittiSequence("kitti_odo", 30);
  DatasetOptions o = fromTruth();
  o.odometry_turn_scale = 0.5;
  o.seed = 3;
  const auto a = readKittiOdometry(seq, o);
  const auto b = readKittiOdometry(seq, o);
  EXPECT_TRUE(a->info().odometry_synthetic);
  EXPECT_NE(a->info().odometry_source.find("synthetic"), std::string::npos);
  EXPECT_NE(a->info().odometry_source.find("seed 3"), std::string::npos);
  EXPECT_NE(a->name().find("synthetic odometry"), std::string::npos);
  bool warned = false;
  for (const auto& w : a->warnings()) warned |= w.find("synthetic") != std::string::npos;
  EXPECT_TRUE(warned);
  for (std::size_t k = 0; k < a->size(); ++k) {
    EXPECT_EQ(a->frame(k).odometry.x, b->frame(k).odometry.x);
    EXPECT_EQ(a->frame(k).odometry.beta, b->frame(k).odometry.beta);
  }
  // Starts at the truth; half the turn (0.58 rad of truth over 29 steps -> about 0.29).
  EXPECT_EQ(a->frame(0).odometry.x, a->frame(0).ground_truth->x);
  EXPECT_NEAR(wrapPi(a->frame(29).odometry.beta), 0.29, 0.1);
  o.seed = 4;
  const auto c = readKittiOdometry(seq, o);
  EXPECT_NE(c->frame(29).odometry.x, a->frame(29).odometry.x);
}

TEST(KittiOdometry, FromParamsTakesTheSimulatorsBiasAndSeed) {
  ParamSet p;
  p.setOrThrow("data_odometry_from_truth", "true");
  p.setOrThrow("sim_turn_scale", 0.97);
  p.setOrThrow("seed", 11.0);
  const DatasetOptions o = DatasetOptions::fromParams(p);
  EXPECT_TRUE(o.data_odometry_from_truth);
  EXPECT_EQ(o.odometry_turn_scale, 0.97);
  EXPECT_EQ(o.seed, 11u);
}

TEST(KittiOdometry, MissingImageNamesTimesLineAndFile) {
  const std::string seq = kittiSequence("kitti_noimg", 5);
  fs::remove(seq + "/image_0/000003.png");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"times.txt:4", "000003.png"});
  fs::remove_all(seq + "/image_0");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"image_0"});
}

TEST(KittiOdometry, CalibWithoutP0IsRefused) {
  const std::string seq = kittiSequence("kitti_nop0", 3);
  test::writeText(seq + "/calib.txt", "P1: 1 0 1 0 0 1 1 0 0 0 1 0\n");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"calib.txt", "P0"});
}

TEST(KittiOdometry, MalformedCalibNamesLineAndField) {
  const std::string seq = kittiSequence("kitti_badcal", 3);
  test::writeText(seq + "/calib.txt", "P0: 7 0 6 0 0 7 1 0 0 0 1 0\nP2: 7 0 6 x 0 7 1 0 0 0 1 0\n");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"calib.txt:2", "P2 value 4", "'x'"});
  test::writeText(seq + "/calib.txt", "P0: 7 0 6 0 0 7 1 0 0 0 1\n");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"calib.txt:1", "11 values"});
  test::writeText(seq + "/calib.txt", "P0 7 0 6 0 0 7 1 0 0 0 1 0\n");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"calib.txt:1", "KEY: values"});
}

TEST(KittiOdometry, PosesNotMatchingTheFramesAreRefused) {
  const std::string seq = kittiSequence("kitti_count", 4);
  const std::string poses = fs::path(seq).parent_path().parent_path().string() + "/poses/07.txt";
  std::string text = test::readFile(poses);
  text = text.substr(0, text.rfind('\n', text.size() - 2) + 1);  // drop the last pose
  test::writeText(poses, text);
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"07.txt", "3 poses", "4 frames"});
}

TEST(KittiOdometry, MalformedPoseNamesLineAndField) {
  const std::string seq = kittiSequence("kitti_badpose", 3);
  const std::string poses = fs::path(seq).parent_path().parent_path().string() + "/poses/07.txt";
  test::writeText(poses, "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 nan\n1 0 0 0 0 1 0 0 0 0 1 2\n");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"07.txt:2", "tz"});
  test::writeText(poses, "1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 1\n1 0 0 0 0 1 0 0 0 0 1 2\n");
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"07.txt:2", "rotation"});
}

TEST(KittiOdometry, TestSequenceWithoutPosesHasNoOdometryEither) {
  // Sequences 11-21 have no poses: without ground truth no odometry can be made.
  const std::string seq = kittiSequence("kitti_test", 3, false);
  test::expectErrorWith([&] { readKittiOdometry(seq, fromTruth()); }, {"07.txt", "ground-truth"});
  test::expectErrorWith([&] { readKittiOdometry(seq); }, {"data_odometry_from_truth"});
}

TEST(KittiOdometry, SharedExcerptSequence90) {
  MONOSCOPE_REQUIRE_SHARED_DATA("kitti/dataset/sequences/90");
  const auto d = openDataset(test::sharedDataDir() + "/kitti/dataset/sequences/90", fromTruth());
  EXPECT_EQ(d->info().format, "kitti");
  ASSERT_EQ(d->size(), 51u);
  ASSERT_TRUE(d->camera());
  EXPECT_EQ(d->camera()->width, 1226);
  EXPECT_EQ(d->camera()->height, 370);
  const Pose2 last = *d->frame(50).ground_truth;
  EXPECT_NEAR(last.x, -0.9814360, 1e-6);
  EXPECT_NEAR(last.y, 59.83857, 1e-5);
  // Nearly straight: the optical axis turned by atan2(-r02, r22).
  EXPECT_NEAR(wrapPi(last.beta), std::atan2(1.674529e-02, 9.998149e-01), 1e-6);
  EXPECT_FALSE(d->image(0).empty());
}

// A ROS 1 bag starts "#ROSBAG V2.0": it is recognised, never read as a CARMEN log, and refused
// with an error that says what it is.
TEST(DatasetFactory, RosBagIsNotMistakenForCarmen) {
  const std::string p = test::tempDir("rosbag_detect") + "/drive.bag";
  test::writeText(p, std::string("#ROSBAG V2.0\n") + std::string(64, '\0'));
  EXPECT_EQ(detectDatasetFormat(p), "rosbag");
  test::expectErrorWith([&] { openDataset(p); }, {"drive.bag", "ROS 1 bag"});
}
