// The KITTI raw-drive reader, on a small drive written from the simulator's trajectory into a
// temp dir (image_00/data + timestamps, oxts/data + timestamps, calib_cam_to_cam.txt in the
// date folder): the OXTS pose as ground truth, the OXTS velocity and yaw rate integrated as
// odometry, the camera from P_rect_00 / S_rect_00, and bad input.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/simulator.h"
#include "reader_test_util.h"
#include "test_support.h"

using namespace monoscope;
namespace fs = std::filesystem;

namespace {

std::string stamp(double s) {  // 2011-09-26 13:02:00 + s
  char buf[64];
  const int m = static_cast<int>(s / 60);
  std::snprintf(buf, sizeof buf, "2011-09-26 13:%02d:%012.9f\n", 2 + m, s - 60 * m);
  return buf;
}

constexpr double kLat0 = 49.011, kLon0 = 8.4237;  // Karlsruhe, degrees

// Writes root/2011_09_26/2011_09_26_drive_0001_sync from the simulator's loop trajectory.
std::string rawDrive(const std::string& tag, std::vector<Pose2>* truthOut) {
  SimulatorOptions so;
  so.sim_frames = 40;
  so.sim_speed_mps = 2.0;
  so.sim_frame_rate_hz = 10.0;
  const std::vector<Pose2> truth = makeTrajectory(so);
  *truthOut = truth;
  const std::string date = test::tempDir(tag) + "/2011_09_26";
  const std::string drive = date + "/2011_09_26_drive_0001_sync";
  test::writeText(date + "/calib_cam_to_cam.txt", test::kKittiCamToCam);
  constexpr double R = 6378137.0, D = M_PI / 180.0;
  const double scale = std::cos(kLat0 * D);
  const double x0 = scale * R * kLon0 * D, y0 = scale * R * std::log(std::tan(M_PI / 4 + kLat0 * D / 2));
  const double dt = 1.0 / so.sim_frame_rate_hz;
  std::string times, otimes;
  fs::create_directories(drive + "/image_00/data");
  fs::create_directories(drive + "/oxts/data");
  const Pose2 start = truth[0];
  for (std::size_t k = 0; k < truth.size(); ++k) {
    times += stamp(0.1 + dt * static_cast<double>(k));
    otimes += stamp(0.1 + dt * static_cast<double>(k) + 0.003);  // OXTS 3 ms after the camera
    // The world of the drive: the trajectory relative to its start (the reader's origin).
    const Pose2& p = truth[k];
    const double x = p.x - start.x, y = p.y - start.y;
    const double lon = (x + x0) / (scale * R) / D;
    const double lat = (2 * std::atan(std::exp((y + y0) / (scale * R))) - M_PI / 2) / D;
    const double yaw = wrapPi(p.beta + M_PI / 2);
    const std::size_t a = k > 0 ? k - 1 : 0, b = k + 1 < truth.size() ? k + 1 : k;
    const double wu = wrapPi(truth[b].beta - truth[a].beta) / (dt * static_cast<double>(b - a));
    char line[1024];
    std::snprintf(line, sizeof line,
                  "%.12f %.12f 115.0 0.01 -0.02 %.12f 0 0 %.9f 0 0 0 0 9.81 0 0 9.81 0 0 %.9f 0 0 "
                  "%.9f 0.3 0.1 4 10 4 4 6\n",
                  lat, lon, yaw, so.sim_speed_mps, wu, wu);
    char name[64];
    std::snprintf(name, sizeof name, "%010zu", k);
    test::writeText(drive + "/oxts/data/" + name + ".txt", line);
    EXPECT_TRUE(cv::imwrite(drive + "/image_00/data/" + name + ".png",
                            cv::Mat(30, 40, CV_8UC1, cv::Scalar(static_cast<double>(k)))));
  }
  test::writeText(drive + "/image_00/timestamps.txt", times);
  test::writeText(drive + "/oxts/timestamps.txt", otimes);
  return drive;
}

}  // namespace

TEST(KittiRaw, DetectedAndReadThroughTheFactory) {
  std::vector<Pose2> truth;
  const std::string drive = rawDrive("raw_basic", &truth);
  EXPECT_EQ(detectDatasetFormat(drive), "kitti-raw");
  const auto d = openDataset(drive);
  EXPECT_EQ(d->info().format, "kitti-raw");
  ASSERT_EQ(d->size(), truth.size());
  ASSERT_TRUE(d->camera());
  EXPECT_EQ(d->camera()->width, 1242);
  EXPECT_EQ(d->camera()->height, 375);
  EXPECT_DOUBLE_EQ(d->camera()->fx, 721.5377);
  EXPECT_FALSE(d->info().odometry_synthetic);
  EXPECT_NEAR(d->frame(1).t - d->frame(0).t, 0.1, 1e-6);
}

TEST(KittiRaw, OxtsPoseIsTheGroundTruthInOurConvention) {
  std::vector<Pose2> truth;
  const auto d = openDataset(rawDrive("raw_truth", &truth));
  for (std::size_t k = 0; k < d->size(); ++k) {
    ASSERT_TRUE(d->frame(k).ground_truth) << k;
    const Pose2 g = *d->frame(k).ground_truth;
    EXPECT_NEAR(g.x, truth[k].x - truth[0].x, 1e-3) << k;
    EXPECT_NEAR(g.y, truth[k].y - truth[0].y, 1e-3) << k;
    EXPECT_NEAR(wrapPi(g.beta - truth[k].beta), 0.0, 1e-9) << k;
  }
}

TEST(KittiRaw, OdometryIntegratesVelocityAndYawRate) {
  std::vector<Pose2> truth;
  const auto d = openDataset(rawDrive("raw_odo", &truth));
  double maxErr = 0;
  for (std::size_t k = 0; k < d->size(); ++k) {
    const Pose2& o = d->frame(k).odometry;
    const Pose2& g = *d->frame(k).ground_truth;
    maxErr = std::max(maxErr, std::hypot(o.x - g.x, o.y - g.y));
    EXPECT_NEAR(wrapPi(o.beta - g.beta), 0.0, 0.05) << k;
  }
  // 8 m of arcs at 2 m/s: the central-difference yaw rate and arc integration stay close.
  EXPECT_LT(maxErr, 0.5);
}

TEST(KittiRaw, MissingImageAndMalformedOxtsNameTheFile) {
  std::vector<Pose2> truth;
  const std::string drive = rawDrive("raw_bad", &truth);
  test::writeText(drive + "/oxts/data/0000000005.txt", "49.0 8.4 115\n");
  test::expectErrorWith([&] { openDataset(drive); }, {"0000000005.txt:1"});
  test::writeText(drive + "/oxts/data/0000000005.txt",
        "49.0 8.4 115 0 0 x 0 0 2 0 0 0 0 9.81 0 0 9.81 0 0 0 0 0 0 0.3 0.1 4 10 4 4 6\n");
  test::expectErrorWith([&] { openDataset(drive); }, {"0000000005.txt:1", "yaw"});
  std::vector<Pose2> t2;
  const std::string drive2 = rawDrive("raw_bad2", &t2);
  fs::remove(drive2 + "/image_00/data/0000000007.png");
  test::expectErrorWith([&] { openDataset(drive2); }, {"timestamps.txt:8", "0000000007.png"});
  test::writeText(drive2 + "/image_00/timestamps.txt", "2011-09-26 13:02:xx\n");
  test::expectErrorWith([&] { openDataset(drive2); }, {"timestamps.txt:1"});
}
