// ROS 1 bags (readRosbag through openDataset): bags written here with rosbag_storage's own
// writer from a small simulated camera log (20 frames, 320 x 240), read back and compared with
// the simulator's frames, camera, odometry and ground truth; then the bad bags.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <opencv2/imgcodecs.hpp>

#include "monoscope/dataset.h"
#include "monoscope/simulator.h"
#include "reader_test_util.h"
#include "test_support.h"

// A message that calls itself sensor_msgs/Image but has another definition (MD5 sum).
namespace monoscope_test {
struct FakeImage {
  std::string text;
};
}  // namespace monoscope_test
namespace ros::message_traits {
template <>
struct MD5Sum<monoscope_test::FakeImage> {
  static const char* value() { return "0123456789abcdef0123456789abcdef"; }
  static const char* value(const monoscope_test::FakeImage&) { return value(); }
};
template <>
struct DataType<monoscope_test::FakeImage> {
  static const char* value() { return "sensor_msgs/Image"; }
  static const char* value(const monoscope_test::FakeImage&) { return value(); }
};
template <>
struct Definition<monoscope_test::FakeImage> {
  static const char* value() { return "string text\n"; }
  static const char* value(const monoscope_test::FakeImage&) { return value(); }
};
}  // namespace ros::message_traits
namespace ros::serialization {
template <>
struct Serializer<monoscope_test::FakeImage> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.text);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};
}  // namespace ros::serialization

namespace monoscope {
namespace {

namespace fs = std::filesystem;

constexpr std::uint32_t kT0 = 1700000000;  // the bags' clock starts at a Unix time

// The simulated log, made once for the whole suite.
const Dataset& simLog() {
  static const std::unique_ptr<Dataset> d = [] {
    ParamSet p;
    p.setOrThrow("sim_frames", "20");
    p.setOrThrow("sim_width", "320");
    p.setOrThrow("sim_height", "240");
    p.setOrThrow("sim_bearings", "false");
    p.setOrThrow("sim_landmarks", "0");
    p.setOrThrow("sim_k1", "-0.05");
    p.setOrThrow("sim_threads", "1");
    const std::string dir = test::tempDir("rosbag_sim");
    simulateLog(SimulatorOptions::fromParams(p), dir);
    return readNativeLog(dir);
  }();
  return *d;
}

ros::Time stampOf(double t) {
  const long long ns = std::llround(t * 1e9);
  return ros::Time(kT0 + static_cast<std::uint32_t>(ns / 1000000000), static_cast<std::uint32_t>(ns % 1000000000));
}

geometry_msgs::Quaternion yawQuaternion(double beta) {
  const double yaw = beta + M_PI / 2;  // our beta = 0 faces +y; ROS yaw = 0 along +x
  geometry_msgs::Quaternion q;
  q.z = std::sin(yaw / 2);
  q.w = std::cos(yaw / 2);
  return q;
}

struct BagSpec {
  std::string image = "raw";  // raw (mono8), rgb8, png, jpeg, none
  bool camera_info = true;
  bool odometry = true;
  bool tf = true;
  std::string distortion_model = "plumb_bob";
  int info_width = 0;  // 0: the simulator's
  std::string encoding = "mono8";
  int bad_compressed_frame = -1;  // this frame's compressed data is garbage
  bool second_image_topic = false;
  bool fake_image_topic = false;
  bool lz4 = false;
  bool bz2 = false;
};

void writeBag(const std::string& path, const BagSpec& s) {
  const Dataset& d = simLog();
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Write);
  if (s.lz4) bag.setCompression(rosbag::compression::LZ4);
  if (s.bz2) bag.setCompression(rosbag::compression::BZ2);
  const PinholeCamera& c = *d.camera();
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& f = d.frame(k);
    const ros::Time t = stampOf(f.t);
    const cv::Mat grey = d.image(k);
    std_msgs::Header h;
    h.stamp = t;
    h.seq = static_cast<std::uint32_t>(k);
    h.frame_id = "camera";
    if (s.image == "raw" || s.image == "rgb8") {
      sensor_msgs::Image im;
      im.header = h;
      im.width = static_cast<std::uint32_t>(grey.cols);
      im.height = static_cast<std::uint32_t>(grey.rows);
      if (s.image == "rgb8") {
        // R = grey, G = 255 - grey, B = grey / 2: the reader must return BGR.
        im.encoding = "rgb8";
        im.step = im.width * 3;
        im.data.resize(im.step * im.height);
        for (int r = 0; r < grey.rows; ++r)
          for (int x = 0; x < grey.cols; ++x) {
            const std::uint8_t g = grey.at<std::uint8_t>(r, x);
            std::uint8_t* p = &im.data[static_cast<std::size_t>(r) * im.step + x * 3];
            p[0] = g;
            p[1] = static_cast<std::uint8_t>(255 - g);
            p[2] = static_cast<std::uint8_t>(g / 2);
          }
      } else {
        im.encoding = s.encoding;
        im.step = im.width;
        im.data.assign(grey.datastart, grey.dataend);
      }
      bag.write("/camera/image_raw", t, im);
      if (s.second_image_topic) bag.write("/camera2/image_raw", t, im);
    } else if (s.image == "png" || s.image == "jpeg") {
      sensor_msgs::CompressedImage im;
      im.header = h;
      im.format = s.image == "png" ? "mono8; png compressed" : "mono8; jpeg compressed";
      cv::imencode(s.image == "png" ? ".png" : ".jpg", grey, im.data);
      if (static_cast<int>(k) == s.bad_compressed_frame) im.data.assign(100, 7);
      bag.write("/camera/image_raw/compressed", t, im);
    }
    if (s.fake_image_topic) bag.write("/fake/image", t, monoscope_test::FakeImage{"x"});
    if (s.camera_info) {
      sensor_msgs::CameraInfo ci;
      ci.header = h;
      ci.width = static_cast<std::uint32_t>(s.info_width ? s.info_width : c.width);
      ci.height = static_cast<std::uint32_t>(c.height);
      ci.distortion_model = s.distortion_model;
      ci.D = {c.k1, c.k2, c.p1, c.p2, c.k3};
      ci.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
      bag.write("/camera/camera_info", t, ci);
    }
    if (s.odometry) {
      nav_msgs::Odometry od;
      od.header = h;
      od.header.frame_id = "odom";
      od.child_frame_id = "base_link";
      od.pose.pose.position.x = f.odometry.x;
      od.pose.pose.position.y = f.odometry.y;
      od.pose.pose.orientation = yawQuaternion(f.odometry.beta);
      bag.write("/odom", t, od);
    }
    if (s.tf && f.ground_truth) {
      tf2_msgs::TFMessage tf;
      geometry_msgs::TransformStamped tr;
      tr.header = h;
      tr.header.frame_id = "world";
      tr.child_frame_id = "base_link";
      tr.transform.translation.x = f.ground_truth->x;
      tr.transform.translation.y = f.ground_truth->y;
      tr.transform.rotation = yawQuaternion(f.ground_truth->beta);
      tf.transforms.push_back(tr);
      bag.write("/tf", t, tf);
    }
  }
  bag.close();
}

std::string bagPath(const std::string& tag) { return test::tempDir("rosbag_" + tag) + "/" + tag + ".bag"; }

DatasetOptions simMount() {
  DatasetOptions o;
  const CameraMount m = simLog().mount();
  o.data_camera_height_m = m.height_m;
  o.data_camera_pitch_rad = m.pitch_rad;
  return o;
}

// The bag's dataset against the simulator's: frames, stamps, odometry, truth, camera, images.
void expectLikeSimulator(const Dataset& b, bool truth, bool exactImages) {
  const Dataset& d = simLog();
  ASSERT_EQ(b.size(), d.size());
  EXPECT_EQ(b.info().format, "rosbag");
  ASSERT_TRUE(b.camera());
  const PinholeCamera& c = *b.camera();
  test::expectIntrinsics(c, d.camera()->width, d.camera()->height, d.camera()->fx, d.camera()->fy,
                         d.camera()->cx, d.camera()->cy);
  EXPECT_DOUBLE_EQ(c.k1, d.camera()->k1);
  EXPECT_NEAR(b.mount().height_m, d.mount().height_m, 1e-12);
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& fb = b.frame(k);
    const Frame& fd = d.frame(k);
    EXPECT_NEAR(fb.t, kT0 + fd.t, 1e-6) << k;  // double at 1.7e9 s: 0.24 us resolution
    EXPECT_NEAR(fb.odometry.x, fd.odometry.x, 1e-9) << k;
    EXPECT_NEAR(fb.odometry.y, fd.odometry.y, 1e-9) << k;
    EXPECT_NEAR(wrapPi(fb.odometry.beta - fd.odometry.beta), 0.0, 1e-9) << k;
    ASSERT_EQ(fb.ground_truth.has_value(), truth) << k;
    if (truth) {
      EXPECT_NEAR(fb.ground_truth->x, fd.ground_truth->x, 1e-9) << k;
      EXPECT_NEAR(fb.ground_truth->y, fd.ground_truth->y, 1e-9) << k;
      EXPECT_NEAR(wrapPi(fb.ground_truth->beta - fd.ground_truth->beta), 0.0, 1e-9) << k;
    }
    EXPECT_TRUE(fb.hasImage());
  }
  for (std::size_t k : {std::size_t{0}, std::size_t{7}, d.size() - 1}) {
    const cv::Mat a = b.image(k), e = d.image(k);
    ASSERT_EQ(a.size(), e.size());
    ASSERT_EQ(a.type(), e.type());
    const double diff = cv::norm(a, e, cv::NORM_INF);
    if (exactImages) EXPECT_EQ(diff, 0.0) << k;
    else EXPECT_LT(cv::norm(a, e, cv::NORM_L1) / a.total(), 4.0) << k;  // JPEG: small mean error
  }
}

TEST(RosBag, RawImagesCameraInfoOdometryAndTfMatchTheSimulator) {
  const std::string p = bagPath("raw");
  writeBag(p, {});
  EXPECT_EQ(detectDatasetFormat(p), "rosbag");  // never a CARMEN log
  const auto b = openDataset(p, simMount());
  expectLikeSimulator(*b, true, true);
  EXPECT_EQ(b->groundTruthTrack().size(), simLog().size());
  EXPECT_FALSE(b->info().odometry_synthetic);
  bool listed = false;
  for (const auto& l : b->info().contents)
    listed |= l.find("/camera/image_raw  sensor_msgs/Image  20 messages  [image 1]  read: the frames") !=
              std::string::npos;
  EXPECT_TRUE(listed);
}

// --export-native writes the bag's images as PNG files beside the native log.
TEST(RosBag, ExportedAsANativeLogWithItsImages) {
  BagSpec s;
  s.image = "jpeg";
  const std::string p = bagPath("export");
  writeBag(p, s);
  const auto b = openDataset(p, simMount());
  const std::string dir = test::tempDir("rosbag_export_native");
  writeNativeLog(*b, dir);
  const auto n = readNativeLog(dir);
  ASSERT_EQ(n->size(), b->size());
  EXPECT_TRUE(n->camera());
  for (std::size_t k : {std::size_t{0}, b->size() - 1}) {
    EXPECT_EQ(cv::norm(n->image(k), b->image(k), cv::NORM_INF), 0.0) << k;
    EXPECT_NEAR(n->frame(k).t, b->frame(k).t, 1e-6);
    EXPECT_TRUE(n->frame(k).ground_truth);
  }
}

TEST(RosBag, CompressedPngImagesInAnLz4BagMatchExactly) {
  BagSpec s;
  s.image = "png";
  s.lz4 = true;
  const std::string p = bagPath("png");
  writeBag(p, s);
  expectLikeSimulator(*openDataset(p, simMount()), true, true);
}

TEST(RosBag, RawImagesInABz2BagMatchExactly) {
  BagSpec s;
  s.bz2 = true;
  const std::string p = bagPath("bz2");
  writeBag(p, s);
  expectLikeSimulator(*openDataset(p, simMount()), true, true);
}

TEST(RosBag, JpegImagesWithoutTfHaveNoGroundTruth) {
  BagSpec s;
  s.image = "jpeg";
  s.tf = false;
  const std::string p = bagPath("jpeg");
  writeBag(p, s);
  const auto b = openDataset(p, simMount());
  expectLikeSimulator(*b, false, false);
  EXPECT_FALSE(b->info().has_ground_truth);
}

TEST(RosBag, Rgb8IsReturnedAsBgr) {
  BagSpec s;
  s.image = "rgb8";
  const std::string p = bagPath("rgb8");
  writeBag(p, s);
  const auto b = openDataset(p, simMount());
  const cv::Mat a = b->image(3), g = simLog().image(3);
  ASSERT_EQ(a.type(), CV_8UC3);
  const cv::Vec3b px = a.at<cv::Vec3b>(100, 150);
  const std::uint8_t v = g.at<std::uint8_t>(100, 150);
  EXPECT_EQ(px[2], v);                                    // R
  EXPECT_EQ(px[1], static_cast<std::uint8_t>(255 - v));  // G
  EXPECT_EQ(px[0], static_cast<std::uint8_t>(v / 2));    // B
}

TEST(RosBag, WithoutCameraInfoThereIsNoCameraAndAWarning) {
  BagSpec s;
  s.camera_info = false;
  const std::string p = bagPath("noinfo");
  writeBag(p, s);
  const auto b = openDataset(p, simMount());
  EXPECT_FALSE(b->camera());
  EXPECT_EQ(b->size(), simLog().size());
  bool warned = false;
  for (const auto& w : b->warnings()) warned |= w.find("CameraInfo") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(RosBag, WithoutOdometryItIsMadeFromTheTfTruthOnlyWhenAsked) {
  BagSpec s;
  s.odometry = false;
  const std::string p = bagPath("noodo");
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); }, {"noodo.bag", "data_odometry_from_truth"});
  DatasetOptions o = simMount();
  o.data_odometry_from_truth = true;
  const auto b = openDataset(p, o);
  EXPECT_TRUE(b->info().odometry_synthetic);
  EXPECT_EQ(b->size(), simLog().size());
}

TEST(RosBag, SeveralImageTopicsAreAnErrorNamingTheParameterUntilOneIsChosen) {
  BagSpec s;
  s.second_image_topic = true;
  const std::string p = bagPath("two");
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); },
                        {"two.bag", "data_bag_image_topic", "/camera/image_raw", "/camera2/image_raw"});
  DatasetOptions o = simMount();
  o.data_bag_image_topic = 2;
  const auto b = openDataset(p, o);
  EXPECT_NE(b->info().name.find("/camera2/image_raw"), std::string::npos);
  // The CameraInfo of /camera/ is the only one: it is taken for /camera2/ too.
  EXPECT_TRUE(b->camera());
  o.data_bag_image_topic = 3;
  test::expectErrorWith([&] { openDataset(p, o); }, {"data_bag_image_topic = 3", "2 image topics"});
}

TEST(RosBag, ATopicWithAnotherDefinitionIsAnErrorNamingTopicAndType) {
  BagSpec s;
  s.image = "none";
  s.fake_image_topic = true;
  const std::string p = bagPath("fake");
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); },
                        {"fake.bag", "/fake/image", "sensor_msgs/Image", "MD5"});
}

TEST(RosBag, EmptyBagAndBagWithoutImagesAreRefused) {
  const std::string e = bagPath("empty");
  {
    rosbag::Bag bag;
    bag.open(e, rosbag::bagmode::Write);
    bag.close();
  }
  EXPECT_EQ(detectDatasetFormat(e), "rosbag");
  test::expectErrorWith([&] { openDataset(e); }, {"empty.bag", "empty"});
  BagSpec s;
  s.image = "none";
  const std::string n = bagPath("noimage");
  writeBag(n, s);
  test::expectErrorWith([&] { openDataset(n); }, {"noimage.bag", "no image topic", "/odom (nav_msgs/Odometry)"});
}

TEST(RosBag, UnsupportedEncodingIsRefusedByName) {
  BagSpec s;
  s.encoding = "bayer_rggb8";
  const std::string p = bagPath("bayer");
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); }, {"bayer.bag", "/camera/image_raw", "bayer_rggb8"});
}

TEST(RosBag, ImageSizeDisagreeingWithCameraInfoIsAnError) {
  BagSpec s;
  s.info_width = 640;
  const std::string p = bagPath("size");
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); }, {"size.bag", "320x240", "640x240"});
  s.image = "png";  // compressed: found when the first image is decoded at open
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); }, {"size.bag", "320x240", "640x240"});
}

TEST(RosBag, EquidistantCameraInfoIsRefusedByName) {
  BagSpec s;
  s.distortion_model = "equidistant";
  const std::string p = bagPath("fisheye");
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); }, {"fisheye.bag", "equidistant"});
}

TEST(RosBag, UndecodableCompressedImageIsAClearError) {
  BagSpec s;
  s.image = "png";
  s.bad_compressed_frame = 5;
  const std::string p = bagPath("badpng");
  writeBag(p, s);
  const auto b = openDataset(p, simMount());  // frame 0 decodes
  EXPECT_FALSE(b->image(4).empty());
  test::expectErrorWith([&] { b->image(5); }, {"badpng.bag", "message 5", "cannot decode"});
  s.bad_compressed_frame = 0;
  writeBag(p, s);
  test::expectErrorWith([&] { openDataset(p, simMount()); }, {"badpng.bag", "message 0", "cannot decode"});
}

TEST(RosBag, TruncatedOrCorruptBagIsAnErrorNamingTheFile) {
  const std::string p = bagPath("whole");
  BagSpec s;
  s.image = "png";
  writeBag(p, s);
  std::string bytes = test::readFile(p);
  const std::string q = bagPath("cut");
  for (const std::size_t n : {std::size_t{13}, std::size_t{100}, std::size_t{5000}, bytes.size() / 2,
                              bytes.size() - 10}) {
    test::writeText(q, bytes.substr(0, n));
    test::expectErrorWith([&] { openDataset(q); }, {"cut.bag"});
  }
  // Bytes flipped inside the index at the end of the file.
  std::string bad = bytes;
  for (std::size_t i = bad.size() - 200; i < bad.size() - 150; ++i) bad[i] = static_cast<char>(0xff);
  test::writeText(q, bad);
  test::expectErrorWith([&] { openDataset(q); }, {"cut.bag"});
}

// Where a field's value starts: the first `name=` after byte `from`.
std::size_t fieldValue(const std::string& bytes, const std::string& name, std::size_t from) {
  const std::size_t at = bytes.find(name + "=", from);
  EXPECT_NE(at, std::string::npos) << name;
  return at + name.size() + 1;
}
void putU32(std::string& bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<char>(v >> (8 * i) & 0xff);
}
std::uint32_t getU32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<std::uint8_t>(bytes[at + i]);
  return v;
}

// Lengths and offsets librosbag would trust are checked first (rosbag_structure.h): each
// damage is an error naming the file, the record's byte and the field, at once and without
// allocating what the damaged field says.
TEST(RosBag, DamagedLengthsCountsAndOffsetsAreRefusedBeforeLibrosbagReadsThem) {
  BagSpec s;
  s.lz4 = true;
  const std::string p = bagPath("lengths");
  writeBag(p, s);
  const std::string bytes = test::readFile(p);
  const std::string q = bagPath("damaged");
  constexpr std::size_t kFirstChunk = 13 + 4104;  // after the line and the 4096-byte bag header
  {  // the first chunk's header length: 3 GB
    std::string b = bytes;
    putU32(b, kFirstChunk, 3000000000u);
    test::writeText(q, b);
    test::expectErrorWith([&] { openDataset(q); }, {"damaged.bag", "byte 4117", "record header of 3000000000 bytes"});
  }
  {  // its decompressed size: 2 GB
    std::string b = bytes;
    putU32(b, fieldValue(b, "size", kFirstChunk), 2000000000u);
    test::writeText(q, b);
    test::expectErrorWith([&] { openDataset(q); }, {"damaged.bag", "byte 4117", "chunk of 2000000000 bytes"});
  }
  {  // one more decompressed byte than lz4 gives
    std::string b = bytes;
    const std::size_t at = fieldValue(b, "size", kFirstChunk);
    putU32(b, at, getU32(b, at) + 1);
    test::writeText(q, b);
    test::expectErrorWith([&] { openDataset(q); }, {"damaged.bag", "byte 4117", "'size' field says"});
  }
  {  // the bag header promises one chunk more
    std::string b = bytes;
    const std::size_t at = fieldValue(b, "chunk_count", 13);
    putU32(b, at, getU32(b, at) + 1);
    test::writeText(q, b);
    test::expectErrorWith([&] { openDataset(q); }, {"damaged.bag", "chunk-info record", "the bag header promises"});
  }
  {  // the first index entry points one byte into a message record
    std::string b = bytes;
    // An index record's header fields in the order rosbag writes them (conn, count, op, ver),
    // then its data length, then entries of time (8 bytes) and offset (4).
    const std::string op = std::string("\x04\0\0\0op=\x04\x08\0\0\0ver=\x01\0\0\0", 20);
    const std::size_t at = b.find(op, kFirstChunk);
    ASSERT_NE(at, std::string::npos);
    const std::size_t entry = at + op.size() + 4;
    putU32(b, entry + 8, getU32(b, entry + 8) + 1);
    test::writeText(q, b);
    test::expectErrorWith([&] { openDataset(q); }, {"damaged.bag", "index entry 0", "where no message record starts"});
  }
}

// An encrypted bag (ROS 1.15's encryptor field in the bag header) is refused by name, before
// librosbag would load the plugin the header names.
TEST(RosBag, EncryptedBagIsRefusedNamingItsEncryptor) {
  const std::string p = bagPath("plain");
  writeBag(p, {});
  const std::string bytes = test::readFile(p);
  // The bag header record at byte 13: the field goes into its header, its padding shrinks.
  const std::uint32_t header_len = getU32(bytes, 13);
  const std::uint32_t data_len = getU32(bytes, 17 + header_len);
  const std::string field = "encryptor=rosbag/AesCbcEncryptor";
  std::string b = bytes.substr(0, 17 + header_len);
  b += std::string(4, '\0') + field;
  putU32(b, b.size() - field.size() - 4, static_cast<std::uint32_t>(field.size()));
  putU32(b, 13, header_len + 4 + static_cast<std::uint32_t>(field.size()));
  const std::uint32_t padding = data_len - 4 - static_cast<std::uint32_t>(field.size());
  b += std::string(4, '\0');
  putU32(b, b.size() - 4, padding);
  b += std::string(padding, ' ') + bytes.substr(21 + header_len + data_len);
  ASSERT_EQ(b.size(), bytes.size());
  const std::string q = bagPath("encrypted");
  test::writeText(q, b);
  test::expectErrorWith([&] { openDataset(q); }, {"encrypted.bag", "encrypted", "rosbag/AesCbcEncryptor"});
}

TEST(RosBag, DatasetCommandListsTopicsAndWhatWasRead) {
  const std::string p = bagPath("cli");
  writeBag(p, {});
  const auto r = test::runCommand(test::cliPath() + " dataset " + p);
  EXPECT_EQ(r.exitCode, 0) << r.out;
  for (const char* s : {"format      rosbag", "frames      20",
                        "topic /camera/camera_info  sensor_msgs/CameraInfo  20 messages  [camera_info 1]  read: the camera",
                        "topic /odom  nav_msgs/Odometry  20 messages  [odometry 1]  read: the odometry",
                        "tf pair 1  world -> base_link  20 transforms  read: the ground truth"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
}

}  // namespace
}  // namespace monoscope
