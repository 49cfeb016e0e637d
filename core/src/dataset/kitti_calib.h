// KITTI's calibration text files: one "KEY: v1 v2 ..." per line (calib.txt of the odometry
// benchmark: P0..P3, Tr; calib_cam_to_cam.txt of the raw drives: calib_time, S_xx, K_xx, D_xx,
// R_xx, T_xx, S_rect_xx, R_rect_xx, P_rect_xx). Values are read as text and parsed when asked
// for, so a file with a date line still reads; every error names the file, line and field.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "monoscope/camera.h"

namespace monoscope::detail {

class KittiCalibFile {
 public:
  // Throws Error "file: cannot open", "file:line: expected 'KEY: values'", or for a key twice.
  static KittiCalibFile read(const std::string& path);

  const std::string& path() const { return path_; }
  bool has(const std::string& key) const { return entries_.count(key) != 0; }
  // The key's values as finite numbers, exactly `expected` of them (0: any number). Throws
  // Error "file: no 'KEY:' line" or "file:line: KEY value i ...".
  std::vector<double> numbers(const std::string& key, std::size_t expected) const;
  // A camera from a 3x4 projection matrix line (P0, P_rect_00, ...): fx = P[0], cx = P[2],
  // fy = P[5], cy = P[6], no distortion (KITTI's images are rectified); width x height given.
  // Throws Error naming the line when the matrix has skew or its third row is not [0 0 1 *].
  PinholeCamera cameraFromProjection(const std::string& key, int width, int height) const;
  long line(const std::string& key) const;  // 0 when absent

 private:
  struct Entry {
    long line = 0;
    std::vector<std::string> values;
  };
  std::string path_;
  std::map<std::string, Entry> entries_;
};

}  // namespace monoscope::detail
