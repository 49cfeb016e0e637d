// Helpers of the reader tests (KITTI, KITTI raw, calibration files).
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/camera.h"
#include "monoscope/error.h"

namespace monoscope::test {

// Writes `text` to `path`, creating its folder.
inline void writeText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// Expects `f` to throw monoscope::Error whose message contains every needle; any other
// exception (a cv::Exception, say) is a failure.
inline void expectErrorWith(const std::function<void()>& f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning " << needles.front();
  } catch (const Error& e) {
    for (const auto& n : needles)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "message '" << e.what() << "' lacks '" << n << "'";
  } catch (const std::exception& e) {
    ADD_FAILURE() << "a non-monoscope exception escaped: " << e.what();
  }
}

// Expects the camera's image size and intrinsics (the values the calibration file holds).
inline void expectIntrinsics(const PinholeCamera& c, int width, int height, double fx, double fy,
                             double cx, double cy) {
  EXPECT_EQ(c.width, width);
  EXPECT_EQ(c.height, height);
  EXPECT_DOUBLE_EQ(c.fx, fx);
  EXPECT_DOUBLE_EQ(c.fy, fy);
  EXPECT_DOUBLE_EQ(c.cx, cx);
  EXPECT_DOUBLE_EQ(c.cy, cy);
}

// A KITTI raw drive's calib_cam_to_cam.txt (the first camera's lines, KITTI's 2011_09_26).
inline const char* kKittiCamToCam =
    "calib_time: 09-Jan-2012 13:57:47\ncorner_dist: 9.950000e-02\n"
    "S_00: 1.392000e+03 5.120000e+02\n"
    "K_00: 9.842439e+02 0 6.900000e+02 0 9.808141e+02 2.331966e+02 0 0 1\n"
    "D_00: -3.728755e-01 2.037299e-01 2.219027e-03 1.383707e-03 -7.233722e-02\n"
    "S_rect_00: 1.242000e+03 3.750000e+02\n"
    "R_rect_00: 1 0 0 0 1 0 0 0 1\n"
    "P_rect_00: 7.215377e+02 0 6.095593e+02 0 0 7.215377e+02 1.728540e+02 0 0 0 1 0\n";

}  // namespace monoscope::test
