// The MRCLAM reader on the real Dataset 6: all five robots load, the heading convention is
// right (the integrated odometry reproduces the known dead-reckoning error), observations and
// the landmark map are consistent with the ground truth.
#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "test_support.h"

using namespace monoscope;

namespace {

const char* kRel = "mrclam/MRCLAM_Dataset6";

std::string dir() { return test::sharedDataDir() + "/" + kRel; }

// Position RMSE of the frames' odometry poses against their ground truth.
double deadReckoningRmse(const Dataset& d, std::size_t* n) {
  double s = 0;
  *n = 0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& f = d.frame(k);
    if (!f.ground_truth) continue;
    const double dx = f.odometry.x - f.ground_truth->x, dy = f.odometry.y - f.ground_truth->y;
    s += dx * dx + dy * dy;
    ++*n;
  }
  return std::sqrt(s / static_cast<double>(*n));
}

}  // namespace

class MrclamRobot : public ::testing::TestWithParam<int> {};

TEST_P(MrclamRobot, LoadsAndReproducesDeadReckoningError) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kRel);
  const int robot = GetParam();
  const auto d = readMrclam(dir(), robot);
  ASSERT_GT(d->size(), 1000u);
  EXPECT_EQ(d->info().format, "mrclam");
  EXPECT_TRUE(d->info().has_bearings);
  EXPECT_TRUE(d->info().has_ground_truth);
  EXPECT_FALSE(d->info().has_images);
  ASSERT_TRUE(d->landmarks().has_value());
  EXPECT_EQ(d->landmarks()->size(), 15u);
  ASSERT_TRUE(d->bearingSensor().has_value());
  EXPECT_DOUBLE_EQ(d->bearingSensor()->fov_half_rad, 0.6);

  // The odometry starts at the ground-truth pose.
  ASSERT_TRUE(d->frame(0).ground_truth);
  EXPECT_NEAR(d->frame(0).odometry.x, d->frame(0).ground_truth->x, 1e-9);
  EXPECT_NEAR(d->frame(0).odometry.y, d->frame(0).ground_truth->y, 1e-9);

  std::size_t n = 0;
  const double rmse = deadReckoningRmse(*d, &n);
  std::printf("robot %d: %zu frames, %zu with ground truth, dead-reckoning RMSE %.3f m\n", robot,
              d->size(), n, rmse);
  // Robot 1's Vicon track ends about 130 s before its odometry does.
  EXPECT_GT(n, d->size() * 8 / 10);
  // The known figure: 1.7 to 4.3 m over the five robots; per robot, the values this reader
  // gives (docs/data.md), which a change of the integration or the heading would move.
  EXPECT_GE(rmse, 1.7 - 0.05);
  EXPECT_LE(rmse, 4.3 + 0.05);
  const double expected[5] = {2.656, 2.972, 4.243, 1.865, 1.739};
  EXPECT_NEAR(rmse, expected[robot - 1], 0.01);

  // Observations: landmark bearings agree with the ground truth (median residual small),
  // which checks the bearing sign and the beta convention together.
  std::vector<double> res;
  std::size_t robotsSeen = 0, total = 0;
  for (std::size_t k = 0; k < d->size(); ++k) {
    const Frame& f = d->frame(k);
    for (const auto& b : f.bearings) {
      ++total;
      EXPECT_TRUE(std::isfinite(b.range_ref_m));
      if (b.landmark_id < 0) {
        EXPECT_GE(b.subject, 1);
        EXPECT_LE(b.subject, 5);
        ++robotsSeen;
        continue;
      }
      if (!f.ground_truth || std::fabs(b.t - f.t) > 1e-9) continue;
      const Landmark* l = d->landmarks()->find(b.landmark_id);
      ASSERT_NE(l, nullptr);
      const double pred = d->bearingSensor()->bearing(*f.ground_truth, l->position.head<2>());
      res.push_back(std::fabs(wrapPi(pred - b.bearing_rad)));
    }
  }
  ASSERT_GT(res.size(), 500u);
  std::nth_element(res.begin(), res.begin() + static_cast<long>(res.size() / 2), res.end());
  const double median = res[res.size() / 2];
  std::printf("robot %d: %zu observations (%zu of robots), median |bearing residual| at ground "
              "truth %.4f rad\n",
              robot, total, robotsSeen, median);
  EXPECT_LT(median, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Dataset6, MrclamRobot, ::testing::Values(1, 2, 3, 4, 5));

TEST(Mrclam, FrameModes) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kRel);
  DatasetOptions rate;
  rate.data_frames = "rate";
  rate.data_frame_rate_hz = 4.0;
  const auto a = readMrclam(dir(), 1, rate);
  for (std::size_t k = 1; k < a->size(); ++k)
    ASSERT_NEAR(a->frame(k).t - a->frame(k - 1).t, 0.25, 1e-6);
  const auto b = readMrclam(dir(), 1);
  std::size_t na = 0, nb = 0;
  for (std::size_t k = 0; k < a->size(); ++k) na += a->frame(k).bearings.size();
  for (std::size_t k = 0; k < b->size(); ++k) {
    nb += b->frame(k).bearings.size();
    if (k > 0) {
      ASSERT_LE(b->frame(k).t - b->frame(k - 1).t, 0.2 + 1e-6);
    }
    for (const auto& o : b->frame(k).bearings) ASSERT_LE(std::fabs(o.t - b->frame(k).t), 0.05);
  }
  EXPECT_EQ(na, nb);  // the same observations, grouped differently
  // Robot 1's one misread barcode (43) is reported with its file and line, and dropped.
  ASSERT_EQ(b->warnings().size(), 1u);
  EXPECT_NE(b->warnings()[0].find("Robot1_Measurement.dat:1098: barcode 43"), std::string::npos)
      << b->warnings()[0];
  EXPECT_EQ(nb, 1941u);  // 1942 measurement lines, one dropped
}

TEST(Mrclam, FactoryPicksReaderAndRobotSuffix) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kRel);
  EXPECT_EQ(detectDatasetFormat(dir()), "mrclam");
  const auto d = openDataset(dir() + "#robot3");
  EXPECT_NE(d->name().find("robot 3"), std::string::npos);
  EXPECT_THROW(readMrclam(dir(), 6), Error);
  // The suffix the GUI also reads: split without throwing, even for an absurd N.
  EXPECT_EQ(splitRobotSuffix("/x/MRCLAM#robot4"), std::make_pair(std::string("/x/MRCLAM"), 4));
  EXPECT_EQ(splitRobotSuffix("/x/MRCLAM").second, 0);
  EXPECT_EQ(splitRobotSuffix("/x#robot99999999999999").second, std::numeric_limits<int>::max());
  EXPECT_THROW(openDataset(dir() + "#robot99999999999999"), Error);
}
