// The factory: opens a path and picks the reader.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <limits>
#include <regex>

#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

namespace monoscope {

std::pair<std::string, int> splitRobotSuffix(const std::string& spec) {
  static const std::regex re("^(.*)#robot([0-9]+)$");
  std::smatch m;
  if (!std::regex_match(spec, m, re)) return {spec, 0};
  // Saturated, never thrown: an absurd N gets readMrclam's "must be 1..5".
  const long long n = std::strtoll(m[2].str().c_str(), nullptr, 10);
  return {m[1].str(), static_cast<int>(std::min<long long>(n, std::numeric_limits<int>::max()))};
}

std::string detectDatasetFormat(const std::string& spec) {
  namespace fs = std::filesystem;
  const std::string path = splitRobotSuffix(spec).first;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (detail::fileExists(detail::joinPath(path, "manifest.txt"))) return "native";
    for (int r = 1; r <= 5; ++r)
      if (detail::fileExists(detail::joinPath(path, "Robot" + std::to_string(r) + "_Odometry.dat")))
        return "mrclam";
    if (detail::fileExists(detail::joinPath(path, "rgb.txt"))) return "tum";
    if (detail::fileExists(detail::joinPath(path, "calib.txt")) &&
        detail::fileExists(detail::joinPath(path, "times.txt")))
      return "kitti";
    if (fs::is_directory(fs::path(path) / "oxts", ec))
      for (int c = 0; c < 4; ++c)
        if (fs::is_directory(fs::path(path) / ("image_0" + std::to_string(c)) / "data", ec))
          return "kitti-raw";
    return "";
  }
  if (fs::is_regular_file(path, ec)) {
    if (fs::path(path).filename() == "manifest.txt") return "native";
    // A ROS 1 bag starts with its version line; it is binary, never a CARMEN log.
    std::ifstream in(path, std::ios::binary);
    char head[13] = {};
    in.read(head, sizeof head);
    if (in.gcount() == 13 && std::string(head, 13) == "#ROSBAG V2.0\n") return "rosbag";
    return "carmen";
  }
  return "";
}

std::unique_ptr<Dataset> openDataset(const std::string& spec, const DatasetOptions& o) {
  namespace fs = std::filesystem;
  auto [path, robot] = splitRobotSuffix(spec);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path + ": no such file or folder");
  const std::string f = detectDatasetFormat(path);
  if (f == "native") {
    const std::string dir = fs::is_directory(path, ec) ? path : fs::path(path).parent_path().string();
    return readNativeLog(dir, o);
  }
  if (f == "mrclam") return readMrclam(path, robot > 0 ? robot : o.data_robot, o);
  if (f == "tum") return readTumRgbd(path, o);
  if (f == "kitti") return readKittiOdometry(path, o);
  if (f == "kitti-raw") return readKittiRaw(path, o);
  if (f == "rosbag") return readRosbag(path, o);
  if (f == "carmen") return readCarmenLog(path, o);
  throw Error(path +
              ": not a dataset Monoscope can read (a native log folder has manifest.txt, an MRCLAM "
              "folder RobotN_Odometry.dat, a TUM RGB-D folder rgb.txt, a KITTI odometry "
              "sequence calib.txt and times.txt, a KITTI raw drive oxts/ and image_0N/data/; a "
              "ROS 1 bag starts '#ROSBAG V2.0'; another file is read as a CARMEN log)");
}

}  // namespace monoscope
