// Calibration files: OpenCV FileStorage, ROS camera_calibration YAML, EuRoC sensor.yaml, KITTI
// calib.txt and calib_cam_to_cam.txt; fisheye models refused by name; malformed YAML never
// lets a cv::Exception out (always monoscope::Error naming the file).
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "monoscope/camera.h"
#include "monoscope/error.h"
#include "reader_test_util.h"
#include "test_support.h"

using namespace monoscope;

namespace {

std::string file(const std::string& tag, const std::string& name, const std::string& text) {
  const std::string p = test::tempDir(tag) + "/" + name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

const char* kRos =
    "image_width: 640\n"
    "image_height: 480\n"
    "camera_name: narrow_stereo\n"
    "camera_matrix:\n"
    "  rows: 3\n"
    "  cols: 3\n"
    "  data: [525.0, 0.0, 319.5, 0.0, 526.0, 239.5, 0.0, 0.0, 1.0]\n"
    "distortion_model: plumb_bob\n"
    "distortion_coefficients:\n"
    "  rows: 1\n"
    "  cols: 5\n"
    "  data: [0.1, -0.2, 0.001, 0.002, 0.003]\n"
    "rectification_matrix:\n"
    "  rows: 3\n"
    "  cols: 3\n"
    "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
    "projection_matrix:\n"
    "  rows: 3\n"
    "  cols: 4\n"
    "  data: [525.0, 0.0, 319.5, 0.0, 0.0, 525.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]\n";

const char* kEuroc =
    "# General sensor definitions.\n"
    "sensor_type: camera\n"
    "comment: VI-Sensor cam0 (MT9M034)\n"
    "\n"
    "# Sensor extrinsics wrt. the body-frame.\n"
    "T_BS:\n"
    "  cols: 4\n"
    "  rows: 4\n"
    "  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
    "         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
    "        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
    "         0.0, 0.0, 0.0, 1.0]\n"
    "\n"
    "# Camera specific definitions.\n"
    "rate_hz: 20\n"
    "resolution: [752, 480]\n"
    "camera_model: pinhole\n"
    "intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv\n"
    "distortion_model: radial-tangential\n"
    "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n";

}  // namespace

TEST(Calibration, RosCameraCalibrationYaml) {
  const std::string p = file("cal_ros", "ost.yaml", kRos);
  EXPECT_EQ(calibrationFormat(p), "ros");
  const PinholeCamera c = readCameraCalibration(p);
  test::expectIntrinsics(c, 640, 480, 525.0, 526.0, 319.5, 239.5);
  EXPECT_EQ(c.k1, 0.1);
  EXPECT_EQ(c.k2, -0.2);
  EXPECT_EQ(c.p1, 0.001);
  EXPECT_EQ(c.p2, 0.002);
  EXPECT_EQ(c.k3, 0.003);
}

TEST(Calibration, RosYamlWithAStandardYamlDirective) {
  const std::string p = file("cal_ros12", "ost.yaml", std::string("%YAML 1.2\n---\n") + kRos);
  EXPECT_EQ(readCameraCalibration(p).fx, 525.0);
}

TEST(Calibration, EurocSensorYaml) {
  const std::string p = file("cal_euroc", "sensor.yaml", kEuroc);
  EXPECT_EQ(calibrationFormat(p), "euroc");
  const PinholeCamera c = readCameraCalibration(p);
  test::expectIntrinsics(c, 752, 480, 458.654, 457.296, 367.215, 248.375);
  EXPECT_EQ(c.k1, -0.28340811);
  EXPECT_EQ(c.p2, 1.76187114e-05);
  EXPECT_EQ(c.k3, 0.0);
}

TEST(Calibration, KittiCalibTxtNeedsTheImageSize) {
  const std::string p =
      file("cal_kitti", "calib.txt",
           "P0: 7.070912e+02 0 6.018873e+02 0 0 7.070912e+02 1.831104e+02 0 0 0 1 0\n"
           "P1: 7.070912e+02 0 6.018873e+02 -3.798145e+02 0 7.070912e+02 1.831104e+02 0 0 0 1 0\n");
  EXPECT_EQ(calibrationFormat(p), "kitti");
  test::expectErrorWith([&] { readCameraCalibration(p); }, {"calib.txt", "image size"});
  const PinholeCamera c = readCameraCalibration(p, 1226, 370);
  EXPECT_EQ(c.width, 1226);
  EXPECT_EQ(c.fx, 707.0912);
  EXPECT_EQ(c.cy, 183.1104);
}

TEST(Calibration, KittiRawCamToCam) {
  const std::string p = file("cal_kitti_raw", "calib_cam_to_cam.txt", test::kKittiCamToCam);
  const PinholeCamera c = readCameraCalibration(p);
  EXPECT_EQ(c.width, 1242);
  EXPECT_EQ(c.height, 375);
  EXPECT_EQ(c.fx, 721.5377);
  EXPECT_FALSE(c.hasDistortion());  // the rectified images
}

TEST(Calibration, OpenCvFileStorageStillRead) {
  PinholeCamera c;
  c.width = 320;
  c.height = 240;
  c.fx = c.fy = 300;
  c.cx = 159.5;
  c.cy = 119.5;
  c.k1 = -0.05;
  const std::string p = test::tempDir("cal_cv") + "/camera.yml";
  c.writeOpenCvCalibration(p);
  EXPECT_EQ(calibrationFormat(p), "opencv");
  EXPECT_EQ(readCameraCalibration(p), c);
}

TEST(Calibration, FisheyeModelsAreRefusedByName) {
  std::string ros = kRos;
  ros.replace(ros.find("plumb_bob"), 9, "equidistant");
  test::expectErrorWith([&] { readCameraCalibration(file("cal_fish1", "ost.yaml", ros)); },
              {"ost.yaml", "'equidistant'", "not supported"});
  std::string eu = kEuroc;
  eu.replace(eu.find("radial-tangential"), 17, "equidistant");
  test::expectErrorWith([&] { readCameraCalibration(file("cal_fish2", "sensor.yaml", eu)); },
              {"sensor.yaml", "'equidistant'"});
  std::string omni = kEuroc;
  omni.replace(omni.find("camera_model: pinhole"), 21, "camera_model: omni");
  test::expectErrorWith([&] { readCameraCalibration(file("cal_fish3", "sensor.yaml", omni)); },
              {"camera model 'omni'"});
  const std::string cv =
      "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\nfisheye_model: 1\n"
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 4\n   cols: 1\n   dt: d\n"
      "   data: [ 0.1, 0.01, 0., 0. ]\n";
  test::expectErrorWith([&] { readCameraCalibration(file("cal_fish4", "camera.yml", cv)); },
              {"camera.yml", "fisheye"});
}

TEST(Calibration, RationalTermsMustBeZero) {
  std::string ros = kRos;
  ros.replace(ros.find("plumb_bob"), 9, "rational_polynomial");
  ros.replace(ros.find("cols: 5"), 7, "cols: 8");
  ros.replace(ros.find("0.002, 0.003]"), 13, "0.002, 0.003, 0.0, 0.0, 0.5]");
  test::expectErrorWith([&] { readCameraCalibration(file("cal_rat", "ost.yaml", ros)); },
              {"ost.yaml", "value 8", "rational"});
}

TEST(Calibration, MalformedRosFieldsNameTheNode) {
  std::string ros = kRos;
  ros.replace(ros.find("cols: 3\n  data: [525.0"), 7, "cols: 4");
  test::expectErrorWith([&] { readCameraCalibration(file("cal_bad1", "ost.yaml", ros)); },
              {"ost.yaml", "camera_matrix"});
  ros = kRos;
  ros.replace(ros.find("image_width: 640"), 16, "image_width: wide");
  test::expectErrorWith([&] { readCameraCalibration(file("cal_bad2", "ost.yaml", ros)); },
              {"ost.yaml", "image_width"});
}

// Inputs of the kind a fuzzer finds: cut short, binary, unbalanced brackets, wrong node kinds.
// Every one is an Error naming the file; none lets a cv::Exception (or anything else) out.
TEST(Calibration, MalformedYamlNeverLetsOpenCvExceptionsOut) {
  const std::string ros = kRos;
  const std::string eu = kEuroc;
  const std::vector<std::string> inputs = {
      ros.substr(0, ros.size() / 2),
      ros.substr(0, 130),
      eu.substr(0, eu.find("0.999557")),
      std::string("camera_matrix: [[[[\n"),
      std::string("camera_matrix:\n  rows: 3\n  cols: 3\n  data: {a: 1}\n"),
      std::string("%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: q\n  data: [1]\n"),
      std::string("%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
                  "  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 2]\n"),
      std::string("%YAML:1.0\ncamera_matrix: !!opencv-matrix\n\t\x01\x02\xff\xfe"),
      std::string("intrinsics: [1, 2, 3\nresolution: 5\n"),
      std::string("intrinsics: \"abc\nresolution: [1, 2]\n"),
      std::string("<?xml version=\"1.0\"?>\n<opencv_storage><camera_matrix type_id=\"opencv-matrix\">"
                  "<rows>3</rows>"),
      std::string("camera_matrix:\n  rows: 3\n   cols: 3\n data: [1, 2, 3]\n"),
      std::string(3, '\0') + "camera_matrix",
  };
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    SCOPED_TRACE("input " + std::to_string(i));
    const std::string p = file("cal_fuzz" + std::to_string(i), "in.yaml", inputs[i]);
    test::expectErrorWith([&] { readCameraCalibration(p); }, {"in.yaml"});
    if (inputs[i].find("opencv-matrix") != std::string::npos)
      test::expectErrorWith([&] { PinholeCamera::readOpenCvCalibration(p); }, {"in.yaml"});
  }
}
