// Datasets: the native format's round trip, the TUM and CARMEN readers' conversions, the
// factory, and bad input for every reader (malformed lines, NaN, timestamps going backwards,
// missing and unreadable images, truncated files: loaded with a warning, or refused).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "reader_test_util.h"
#include "test_support.h"

using namespace monoscope;
namespace fs = std::filesystem;

namespace {

void write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

void writePng(const std::string& path, int seed) {
  cv::Mat m(24, 32, CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>(x * 7 + y * 3 + seed);
  fs::create_directories(fs::path(path).parent_path());
  ASSERT_TRUE(cv::imwrite(path, m));
}

// Expects `f` to throw an Error whose message contains every needle (reader_test_util.h).
void expectError(const std::function<void()>& f, const std::vector<std::string>& needles) {
  test::expectErrorWith(f, needles);
}

bool anyWarning(const Dataset& d, const std::string& needle) {
  for (const auto& w : d.warnings())
    if (w.find(needle) != std::string::npos) return true;
  return false;
}

// ---- a small native log
std::string nativeLog(const std::string& tag) {
  const std::string dir = test::tempDir(tag);
  write(dir + "/manifest.txt",
        "# test log\nformat monoscope-log\nversion 1\nname unit test log\nunits m rad s\n"
        "camera_width 32\ncamera_height 24\ncamera_fx 30\ncamera_fy 30\ncamera_cx 15.5\n"
        "camera_cy 11.5\ncamera_k1 -0.1\nmount_height_m 0.4\nmount_pitch_rad -0.05\n");
  write(dir + "/odometry.txt", "# t x y beta\n0.0 0 0 0\n0.1 0 0.1 0\n0.2 0 0.2 0.1\n0.3 0 0.3 0.2\n");
  write(dir + "/images.txt", "0.0 img/0.png\n0.1 img/1.png\n0.2 img/2.png\n0.3 img/3.png\n");
  for (int i = 0; i < 4; ++i) writePng(dir + "/img/" + std::to_string(i) + ".png", i);
  write(dir + "/groundtruth.txt", "0.0 0 0 0\n0.15 0 0.15 0\n0.3 0 0.32 0.2\n");
  write(dir + "/bearings.txt", "0.1 0.2 7 3.5\n0.1 -0.3 8\n0.3 0.1 7\n");
  write(dir + "/landmarks.txt", "# descriptor: test3\n7 1 2 0.5 0.1 0.2 0.3\n8 -1 4 1.5 0.4 0.5 0.6\n");
  return dir;
}

}  // namespace

TEST(NativeLog, Reads) {
  const auto d = readNativeLog(nativeLog("native"));
  EXPECT_EQ(d->info().name, "unit test log");
  ASSERT_EQ(d->size(), 4u);
  EXPECT_TRUE(d->info().has_images && d->info().has_bearings && d->info().has_ground_truth);
  EXPECT_DOUBLE_EQ(d->frame(2).odometry.beta, 0.1);
  ASSERT_TRUE(d->frame(1).ground_truth);
  EXPECT_NEAR(d->frame(1).ground_truth->y, 0.1, 1e-12);  // interpolated
  EXPECT_NEAR(d->frame(3).ground_truth->y, 0.32, 1e-12);
  EXPECT_EQ(d->frame(1).bearings.size(), 2u);
  EXPECT_EQ(d->frame(1).bearings[0].landmark_id, 7);
  EXPECT_DOUBLE_EQ(d->frame(1).bearings[0].range_ref_m, 3.5);
  EXPECT_TRUE(std::isnan(d->frame(1).bearings[1].range_ref_m));
  ASSERT_TRUE(d->camera());
  EXPECT_DOUBLE_EQ(d->camera()->k1, -0.1);
  EXPECT_DOUBLE_EQ(d->mount().height_m, 0.4);
  ASSERT_TRUE(d->landmarks());
  EXPECT_EQ(d->landmarks()->descriptor_type, "test3");
  ASSERT_NE(d->landmarks()->find(8), nullptr);
  EXPECT_EQ(d->landmarks()->find(8)->descriptor.size(), 3u);
  EXPECT_DOUBLE_EQ(d->landmarks()->find(8)->position.z(), 1.5);
  const cv::Mat img = d->image(2);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.at<uint8_t>(0, 0), 2);
  EXPECT_EQ(d->frameNearest(0.26), 3u);
  EXPECT_THROW(d->frame(4), Error);
  EXPECT_EQ(detectDatasetFormat(d->info().source), "native");
}

TEST(NativeLog, WriteThenReadGivesTheSameLog) {
  const auto a = readNativeLog(nativeLog("native-a"));
  const std::string out = test::tempDir("native-b");
  writeNativeLog(*a, out);
  const auto b = readNativeLog(out);
  ASSERT_EQ(a->size(), b->size());
  for (std::size_t k = 0; k < a->size(); ++k) {
    EXPECT_EQ(a->frame(k).t, b->frame(k).t);
    EXPECT_EQ(a->frame(k).odometry, b->frame(k).odometry);
    EXPECT_EQ(fs::weakly_canonical(a->frame(k).image_path), fs::weakly_canonical(b->frame(k).image_path));
    EXPECT_EQ(a->frame(k).ground_truth.has_value(), b->frame(k).ground_truth.has_value());
    ASSERT_EQ(a->frame(k).bearings.size(), b->frame(k).bearings.size());
    for (std::size_t i = 0; i < a->frame(k).bearings.size(); ++i)
      EXPECT_EQ(a->frame(k).bearings[i].bearing_rad, b->frame(k).bearings[i].bearing_rad);
  }
  EXPECT_EQ(*a->camera(), *b->camera());
  EXPECT_EQ(a->mount(), b->mount());
  EXPECT_EQ(a->groundTruthTrack().size(), b->groundTruthTrack().size());
  ASSERT_EQ(a->landmarks()->size(), b->landmarks()->size());
  EXPECT_EQ(a->landmarks()->landmarks[1].position, b->landmarks()->landmarks[1].position);
  EXPECT_EQ(a->landmarks()->landmarks[1].descriptor, b->landmarks()->landmarks[1].descriptor);
  EXPECT_EQ(b->info().name, "unit test log");
}

TEST(NativeLog, BadInput) {
  // Malformed line.
  {
    const std::string d = nativeLog("bad1");
    write(d + "/odometry.txt", "0.0 0 0 0\n0.1 0 0.1\n0.2 0 0.2 0\n");
    expectError([&] { readNativeLog(d); }, {"odometry.txt:2", "malformed"});
  }
  // NaN.
  {
    const std::string d = nativeLog("bad2");
    write(d + "/odometry.txt", "0.0 0 0 0\n0.1 0 nan 0\n");
    expectError([&] { readNativeLog(d); }, {"odometry.txt:2", "NaN"});
  }
  // Not a number.
  {
    const std::string d = nativeLog("bad3");
    write(d + "/groundtruth.txt", "0.0 0 0 0\n0.1 0 x1 0\n");
    expectError([&] { readNativeLog(d); }, {"groundtruth.txt:2", "not a number"});
  }
  // Non-monotonic timestamps (odometry, images, bearings).
  {
    const std::string d = nativeLog("bad4");
    write(d + "/odometry.txt", "0.0 0 0 0\n0.2 0 0.1 0\n0.1 0 0.2 0\n");
    expectError([&] { readNativeLog(d); }, {"odometry.txt:3", "non-monotonic"});
    const std::string e = nativeLog("bad4b");
    write(e + "/images.txt", "0.1 img/1.png\n0.0 img/0.png\n");
    expectError([&] { readNativeLog(e); }, {"images.txt:2", "non-monotonic"});
    const std::string f = nativeLog("bad4c");
    write(f + "/bearings.txt", "0.2 0.1 7\n0.1 0.1 7\n");
    expectError([&] { readNativeLog(f); }, {"bearings.txt:2", "non-monotonic"});
  }
  // An observation outside the frames' time span: dropped with a warning.
  {
    const std::string d = nativeLog("bad4d");
    write(d + "/bearings.txt", "0.1 0.1 7\n5.0 0.1 7\n");
    const auto ds = readNativeLog(d);
    EXPECT_TRUE(anyWarning(*ds, "bearings.txt:2: observation outside"));
    std::size_t n = 0;
    for (std::size_t k = 0; k < ds->size(); ++k) n += ds->frame(k).bearings.size();
    EXPECT_EQ(n, 1u);
  }
  // Missing image.
  {
    const std::string d = nativeLog("bad5");
    fs::remove(d + "/img/2.png");
    expectError([&] { readNativeLog(d); }, {"images.txt:3", "not found"});
  }
  // Unreadable image (not an image at all).
  {
    const std::string d = nativeLog("bad6");
    write(d + "/img/1.png", "this is not a PNG file");
    expectError([&] { readNativeLog(d); }, {"images.txt:2", "unreadable"});
  }
  // An image whose header is fine but whose data is cut: refused when it is loaded.
  {
    const std::string d = nativeLog("bad7");
    const std::string png = test::readFile(d + "/img/1.png");
    write(d + "/img/1.png", png.substr(0, png.size() / 2));
    const auto ds = readNativeLog(d);
    expectError([&] { ds->image(1); }, {"img/1.png", "cannot read image"});
    EXPECT_FALSE(ds->image(0).empty());
  }
  // Truncated last line: loaded without it, with a warning naming file and line; or refused.
  {
    const std::string d = nativeLog("bad8");
    write(d + "/odometry.txt", "0.0 0 0 0\n0.1 0 0.1 0\n0.2 0 0.2 0\n0.3 0 0.");
    const auto ds = readNativeLog(d);
    EXPECT_EQ(ds->size(), 3u);
    EXPECT_TRUE(anyWarning(*ds, "odometry.txt:4: truncated last line"));
    DatasetOptions strict;
    strict.data_strict = true;
    expectError([&] { readNativeLog(d, strict); }, {"odometry.txt:4", "truncated"});
    // A complete last line without a final newline is fine.
    write(d + "/odometry.txt", "0.0 0 0 0\n0.1 0 0.1 0");
    EXPECT_EQ(readNativeLog(d, strict)->size(), 2u);
  }
  // Manifest errors.
  {
    const std::string d = nativeLog("bad9");
    write(d + "/manifest.txt", "format something-else\n");
    expectError([&] { readNativeLog(d); }, {"manifest.txt:1", "monoscope-log"});
    write(d + "/manifest.txt", "format monoscope-log\ncamera_fx -3\n");
    expectError([&] { readNativeLog(d); }, {"manifest.txt:2", "focal"});
    write(d + "/manifest.txt", "format monoscope-log\nmount_height_m inf\n");
    expectError([&] { readNativeLog(d); }, {"manifest.txt:2", "infinite"});
    fs::remove(d + "/odometry.txt");
    write(d + "/manifest.txt", "format monoscope-log\n");
    expectError([&] { readNativeLog(d); }, {"odometry.txt", "no such file"});
  }
  // Landmark map errors.
  {
    const std::string d = nativeLog("bad10");
    write(d + "/landmarks.txt", "1 0 0 0\n1 1 1 1\n");
    expectError([&] { readNativeLog(d); }, {"landmarks.txt", "twice"});
    write(d + "/landmarks.txt", "1 0 0 0 0.5\n2 1 1 1 0.5 0.6\n");
    expectError([&] { readNativeLog(d); }, {"landmarks.txt:2", "descriptor"});
  }
}

// ---- MRCLAM (a small synthetic folder in the real layout)
namespace {
std::string mrclamFolder(const std::string& tag) {
  const std::string d = test::tempDir(tag);
  write(d + "/Barcodes.dat", "# Subject # Barcode #\n1 5\n2 14\n6 63\n7 81\n");
  write(d + "/Landmark_Groundtruth.dat", "# s x y sx sy\n6 1.0 2.0 0.001 0.001\n7 3.0 -1.0 0 0\n");
  write(d + "/Robot1_Groundtruth.dat", "# t x y theta\n100.0 0 0 0\n100.5 0.05 0 0\n101.0 0.1 0 0\n102.0 0.2 0 0\n");
  write(d + "/Robot1_Odometry.dat", "# t v w\n100.0 0.1 0\n100.5 0.1 0\n101.0 0.1 0\n101.5 0.1 0\n102.0 0 0\n");
  write(d + "/Robot1_Measurement.dat", "# t s r b\n100.2 63 2.0 0.5\n100.2 81 3.2 -0.3\n101.1 14 1.0 0.1\n101.3 99 1.0 0.1\n");
  return d;
}
}  // namespace

TEST(MrclamReader, ConvertsHeadingAndIntegratesOdometry) {
  const auto d = readMrclam(mrclamFolder("mr"), 1);
  // theta = 0 (facing +x) is beta = -pi/2, stored as 3pi/2; driving at 0.1 m/s along +x.
  EXPECT_NEAR(d->frame(0).odometry.beta, 1.5 * kPi, 1e-12);
  const Frame& last = d->frame(d->size() - 1);
  EXPECT_NEAR(last.t, 102.0, 1e-12);
  EXPECT_NEAR(last.odometry.x, 0.2, 1e-12);
  EXPECT_NEAR(last.odometry.y, 0.0, 1e-12);
  ASSERT_TRUE(last.ground_truth);
  EXPECT_NEAR(last.ground_truth->x, 0.2, 1e-12);
  // Observations: landmark 6 and 7 by barcode; robot 2 kept with landmark_id -1; 99 dropped.
  std::vector<BearingObservation> all;
  for (std::size_t k = 0; k < d->size(); ++k)
    for (const auto& b : d->frame(k).bearings) all.push_back(b);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].landmark_id, 6);
  EXPECT_EQ(all[0].barcode, 63);
  EXPECT_DOUBLE_EQ(all[0].range_ref_m, 2.0);
  EXPECT_EQ(all[1].landmark_id, 7);
  EXPECT_EQ(all[2].landmark_id, -1);
  EXPECT_EQ(all[2].subject, 2);
  EXPECT_TRUE(anyWarning(*d, "Robot1_Measurement.dat:5: barcode 99"));
  ASSERT_TRUE(d->landmarks());
  EXPECT_FALSE(d->landmarks()->find(6)->has_height);
  EXPECT_EQ(d->landmarks()->find(7)->barcode, 81);
  // Frames: one per burst, gaps filled at the frame rate (5 Hz).
  for (std::size_t k = 1; k < d->size(); ++k)
    EXPECT_LE(d->frame(k).t - d->frame(k - 1).t, 0.2 + 1e-9);
  // A turning robot: omega = pi/2 rad/s for 1 s at 0 speed turns by pi/2 on the spot.
  const std::string d2 = mrclamFolder("mr-turn");
  write(d2 + "/Robot1_Odometry.dat", "100.0 0 1.5707963267948966\n101.0 0 0\n102.0 0 0\n");
  const auto t = readMrclam(d2, 1);
  EXPECT_NEAR(wrapPi(t->frame(t->size() - 1).odometry.beta - (1.5 * kPi + kPi / 2)), 0.0, 1e-12);
  // An arc: v = 1, omega = 1 for pi/2 s from facing +y ends at (-1, 1) relative.
  write(d2 + "/Robot1_Groundtruth.dat", "100.0 0 0 1.5707963267948966\n102.0 0 0 0\n");
  write(d2 + "/Robot1_Odometry.dat", "100.0 1 1\n101.5707963267948966 0 0\n102.0 0 0\n");
  const auto arc = readMrclam(d2, 1);
  const Pose2 e = arc->frame(arc->size() - 1).odometry;
  EXPECT_NEAR(e.x, -1.0, 1e-9);
  EXPECT_NEAR(e.y, 1.0, 1e-9);
}

TEST(MrclamReader, BadInput) {
  {
    const std::string d = mrclamFolder("mrb1");
    write(d + "/Robot1_Odometry.dat", "100.0 0.1 0\n100.5 0.1\n101.0 0.1 0\n");
    expectError([&] { readMrclam(d, 1); }, {"Robot1_Odometry.dat:2", "malformed"});
  }
  {
    const std::string d = mrclamFolder("mrb2");
    write(d + "/Robot1_Groundtruth.dat", "100.0 0 0 0\n100.5 NaN 0 0\n");
    expectError([&] { readMrclam(d, 1); }, {"Robot1_Groundtruth.dat:2", "NaN"});
  }
  {
    const std::string d = mrclamFolder("mrb3");
    write(d + "/Robot1_Measurement.dat", "100.2 63 2.0 0.5\n100.1 81 3.2 -0.3\n");
    expectError([&] { readMrclam(d, 1); }, {"Robot1_Measurement.dat:2", "non-monotonic"});
  }
  {
    const std::string d = mrclamFolder("mrb4");
    write(d + "/Robot1_Odometry.dat", "100.0 0.1 0\n100.5 0.1 0\n101.0 0.1 0\n101.5 0.1 0\n102.0 0 ");
    const auto ds = readMrclam(d, 1);
    EXPECT_TRUE(anyWarning(*ds, "Robot1_Odometry.dat:5: truncated last line"));
    EXPECT_NEAR(ds->frame(ds->size() - 1).t, 101.5, 1e-12);
    DatasetOptions strict;
    strict.data_strict = true;
    expectError([&] { readMrclam(d, 1, strict); }, {"Robot1_Odometry.dat:5", "truncated"});
  }
  {
    const std::string d = mrclamFolder("mrb5");
    fs::remove(d + "/Robot1_Odometry.dat");
    expectError([&] { readMrclam(d, 1); }, {"Robot1_Odometry.dat", "no such file"});
    expectError([&] { readMrclam(d, 0); }, {"robot 0"});
  }
}

// ---- TUM RGB-D
namespace {
std::string tumFolder(const std::string& tag) {
  const std::string d = test::tempDir(tag);
  write(d + "/rgb.txt", "# color images\n# file: 'x.bag'\n# timestamp filename\n"
                        "10.00 rgb/10.00.png\n10.10 rgb/10.10.png\n10.20 rgb/10.20.png\n");
  for (const char* n : {"10.00", "10.10", "10.20"}) writePng(d + "/rgb/" + n + ".png", 1);
  // The optical axis (camera z) along world +x: a rotation of +90 deg about world y.
  const double s = std::sqrt(0.5);
  write(d + "/groundtruth.txt",
        "# timestamp tx ty tz qx qy qz qw\n"
        "9.99 1.0 2.0 0.7 0 " + std::to_string(s) + " 0 " + std::to_string(s) + "\n"
        "10.05 1.5 2.0 0.7 0 " + std::to_string(s) + " 0 " + std::to_string(s) + "\n"
        "10.12 2.0 2.0 0.7 0 " + std::to_string(s) + " 0 " + std::to_string(s) + "\n"
        "10.21 2.5 2.0 0.7 0 " + std::to_string(s) + " 0 " + std::to_string(s) + "\n");
  return d;
}
}  // namespace

TEST(TumReader, ReadsFramesAndGroundTruth) {
  const std::string dir = tumFolder("tum");
  EXPECT_EQ(detectDatasetFormat(dir), "tum");
  const auto d = openDataset(dir);
  ASSERT_EQ(d->size(), 3u);
  ASSERT_TRUE(d->frame(1).ground_truth);
  EXPECT_NEAR(d->frame(1).ground_truth->x, 1.5 + 0.5 * 0.05 / 0.07, 1e-6);
  // Facing +x is beta = -pi/2 (3pi/2).
  EXPECT_NEAR(d->frame(1).ground_truth->beta, 1.5 * kPi, 1e-6);
  EXPECT_NEAR(d->mount().height_m, 0.7, 1e-12);
  EXPECT_TRUE(anyWarning(*d, "no wheel odometry"));
  EXPECT_FALSE(d->image(0).empty());
}

TEST(TumReader, BadInput) {
  {
    const std::string d = tumFolder("tumb1");
    fs::remove(d + "/rgb/10.10.png");
    expectError([&] { readTumRgbd(d); }, {"rgb.txt:5", "not found"});
  }
  {
    const std::string d = tumFolder("tumb2");
    write(d + "/rgb/10.20.png", "garbage");
    expectError([&] { readTumRgbd(d); }, {"rgb.txt:6", "unreadable"});
  }
  {
    const std::string d = tumFolder("tumb3");
    write(d + "/groundtruth.txt", "9.99 1 2 0.7 0 0 0 1\n10.05 1 2 nan 0 0 0 1\n");
    expectError([&] { readTumRgbd(d); }, {"groundtruth.txt:2", "NaN"});
    write(d + "/groundtruth.txt", "9.99 1 2 0.7 0 0 0 1\n10.05 1 2 0.7 0 0 0\n10.06 1 2 0.7 0 0 0 1\n");
    expectError([&] { readTumRgbd(d); }, {"groundtruth.txt:2", "malformed"});
    write(d + "/groundtruth.txt", "9.99 1 2 0.7 0 0 0 1\n9.98 1 2 0.7 0 0 0 1\n");
    expectError([&] { readTumRgbd(d); }, {"groundtruth.txt:2", "non-monotonic"});
    write(d + "/groundtruth.txt", "9.99 1 2 0.7 0 0 0 1\n10.05 1 2 0.7 0 0");
    const auto ds = readTumRgbd(d);
    EXPECT_TRUE(anyWarning(*ds, "groundtruth.txt:2: truncated"));
  }
}

// ---- CARMEN
TEST(CarmenReader, ReadsOdomAndTruepos) {
  const std::string dir = test::tempDir("carmen");
  const std::string p = dir + "/run.log";
  write(p, "# CARMEN Logfile\nPARAM robot_odometry_turn_scale 0.9638 host 0\n"
           "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\n"
           "FLASER 3 1 1 1 0 0 0 0 0 0 100.05 host 100.05\n"
           "TRUEPOS 1.0 2.1 1.5707963 1.0 2.0 0.0 100.05 host 100.05\n"
           "ODOM 1.1 2.0 0.0 0.1 0 0 100.1 host 100.1\n"
           "ODOM 1.2 2.0 3.14159265 0.1 0 0 100.2 host 100.2\n"
           "TRUEPOS 1.2 2.1 1.5707963 1.2 2.0 0.0 100.25 host 100.25\n");
  EXPECT_EQ(detectDatasetFormat(p), "carmen");
  const auto d = openDataset(p);
  ASSERT_EQ(d->size(), 3u);
  EXPECT_NEAR(d->frame(0).odometry.beta, 1.5 * kPi, 1e-12);      // theta 0 -> facing +x
  EXPECT_NEAR(d->frame(2).odometry.beta, kPi / 2, 1e-7);         // theta pi -> facing -x
  ASSERT_TRUE(d->frame(1).ground_truth);
  EXPECT_NEAR(d->frame(1).ground_truth->x, 1.05, 1e-9);  // interpolated at 100.1
  EXPECT_NEAR(wrapPi(d->frame(1).ground_truth->beta), 0.0, 1e-6);  // theta pi/2 -> facing +y
  EXPECT_FALSE(d->frame(0).ground_truth);
  EXPECT_TRUE(anyWarning(*d, "1 FLASER lines skipped"));
}

TEST(CarmenReader, BadInput) {
  const std::string dir = test::tempDir("carmenb");
  const std::string p = dir + "/run.log";
  write(p, "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\nODOM 1.0 2.0 0.0 0.1 0 100.1\n");
  expectError([&] { readCarmenLog(p); }, {"run.log:2", "malformed ODOM"});
  write(p, "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\nODOM 1.0 nan 0.0 0.1 0 0 100.1 h 1\n");
  expectError([&] { readCarmenLog(p); }, {"run.log:2", "NaN"});
  write(p, "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\nODOM 1.0 2.0 0.0 0.1 0 0 99.0 h 1\n");
  expectError([&] { readCarmenLog(p); }, {"run.log:2", "non-monotonic"});
  write(p, "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\nODOM 1.1 2.0 0.0 0.1 0 0 100.1 h 1\nODOM 1.2 2.0");
  const auto d = readCarmenLog(p);
  EXPECT_EQ(d->size(), 2u);
  EXPECT_TRUE(anyWarning(*d, "run.log:3: truncated last line"));
  write(p, "FLASER 1 2 3\n");
  expectError([&] { readCarmenLog(p); }, {"no ODOM"});
}

TEST(OpenDataset, RefusesUnknownPaths) {
  const std::string dir = test::tempDir("empty");
  expectError([&] { openDataset(dir); }, {dir, "not a dataset"});
  expectError([&] { openDataset(dir + "/nothing"); }, {"no such file"});
}
