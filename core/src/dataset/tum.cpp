// TUM RGB-D folders (Sturm et al., IROS 2012): rgb.txt and groundtruth.txt.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

namespace monoscope {

std::unique_ptr<Dataset> readTumRgbd(const std::string& dir, const DatasetOptions& o) {
  namespace fs = std::filesystem;
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  if (!fs::is_directory(dir)) throw Error(dir + ": not a folder (a TUM RGB-D sequence is a folder)");
  auto ds = std::make_unique<MemoryDataset>();
  auto& warn = ds->warning_list;

  // Ground truth: t tx ty tz qx qy qz qw. Pose2: (tx, ty) and the heading of the optical axis
  // projected on the floor (the motion-capture frame's z is up).
  const std::string gpath = detail::joinPath(dir, "groundtruth.txt");
  std::vector<double> heights;
  if (detail::fileExists(gpath)) {
    detail::TextTableOptions to;
    to.min_fields = to.max_fields = 8;
    to.strict = o.data_strict;
    detail::TimeColumn timeColumn(gpath, true);
    for (const auto& r : detail::readTextTable(gpath, to, &warn)) {
      const double t = timeColumn.read(r);
      double v[7];
      static const char* names[7] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};
      for (int i = 0; i < 7; ++i) v[i] = detail::fieldNumber(gpath, r, 1 + i, names[i]);
      Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
      const double n = q.norm();
      if (std::fabs(n - 1.0) > 1e-2)
        throw Error(fileLineMessage(gpath, r.line,
                                    "quaternion norm " + std::to_string(n) + " is not 1"));
      q.normalize();
      const Eigen::Vector3d axis = q * Eigen::Vector3d::UnitZ();
      if (std::hypot(axis.x(), axis.y()) < 1e-6) {
        warn.push_back(fileLineMessage(gpath, r.line,
                                       "optical axis vertical: no floor heading, pose skipped"));
        continue;
      }
      ds->ground_truth_track.push_back(
          {t, Pose2(v[0], v[1], wrapTwoPi(std::atan2(-axis.x(), axis.y())))});
      heights.push_back(v[2]);
    }
  } else {
    warn.push_back(gpath + ": no ground truth; frames have zero odometry");
  }

  // Frames: rgb.txt (t path).
  const std::string rpath = detail::joinPath(dir, "rgb.txt");
  detail::TextTableOptions to;
  to.min_fields = to.max_fields = 2;
  to.strict = o.data_strict;
  detail::TimeColumn timeColumn(rpath, true);
  std::vector<double> gtTimes;
  for (const auto& p : ds->ground_truth_track) gtTimes.push_back(p.t);
  long firstImageLine = 0;
  std::string firstImage;
  for (const auto& r : detail::readTextTable(rpath, to, &warn)) {
    Frame f;
    f.t = timeColumn.read(r);
    f.image_path = detail::joinPath(dir, r.fields[1]);
    if (firstImageLine == 0) {
      firstImageLine = r.line;
      firstImage = f.image_path;
    }
    if (!detail::fileExists(f.image_path))
      throw Error(fileLineMessage(rpath, r.line, "image '" + r.fields[1] + "' not found"));
    if (!cv::haveImageReader(f.image_path))
      throw Error(fileLineMessage(rpath, r.line,
                                  "image '" + r.fields[1] + "' is unreadable (not an image)"));
    f.ground_truth = detail::interpolatePose(ds->ground_truth_track, f.t, 0.1);
    if (!f.ground_truth && !gtTimes.empty()) {
      auto it = std::lower_bound(gtTimes.begin(), gtTimes.end(), f.t);
      std::size_t j = it == gtTimes.end() ? gtTimes.size() - 1
                                          : static_cast<std::size_t>(it - gtTimes.begin());
      if (j > 0 && std::fabs(gtTimes[j - 1] - f.t) < std::fabs(gtTimes[j] - f.t)) --j;
      if (std::fabs(gtTimes[j] - f.t) <= o.data_max_time_diff_s)
        f.ground_truth = ds->ground_truth_track[j].pose;
    }
    ds->frames.push_back(std::move(f));
  }
  // TUM has no wheel odometry: the odometry is the ground truth's floor projection, held over
  // frames without one.
  Pose2 last(0, 0, 0);
  bool any = false;
  for (auto& f : ds->frames) {
    if (f.ground_truth) {
      last = *f.ground_truth;
      any = true;
    }
    f.odometry = last;
  }
  if (any)
    warn.push_back(dir + ": TUM RGB-D has no wheel odometry: each frame's odometry is its "
                         "ground truth's floor projection (perfect odometry)");

  // Camera: camera.yml (a calibration file, camera.h) in the folder, else TUM's ROS default intrinsics.
  const std::string cpath = detail::joinPath(dir, "camera.yml");
  if (detail::fileExists(cpath)) {
    ds->camera_ = readCameraCalibration(cpath);  // OpenCV, ROS or EuRoC YAML
  } else {
    PinholeCamera c;
    c.width = 640;
    c.height = 480;
    c.fx = c.fy = 525.0;
    c.cx = 319.5;
    c.cy = 239.5;
    ds->camera_ = c;
    warn.push_back(dir + ": no camera.yml: using TUM's default intrinsics (fx = fy = 525, "
                         "cx = 319.5, cy = 239.5, no distortion)");
  }
  CameraMount m;  // the ground truth is the camera's own pose: no offsets, level
  if (!heights.empty()) {
    std::nth_element(heights.begin(), heights.begin() + static_cast<long>(heights.size() / 2),
                     heights.end());
    m.height_m = heights[heights.size() / 2];
  }
  ds->mount_ = m;
  // The camera must fit the images (the first one): refused with camera.yml, a warning with
  // the assumed default intrinsics.
  if (firstImageLine)
    detail::checkImageSize(rpath, firstImageLine, firstImage, *ds->camera_,
                           detail::fileExists(cpath), &warn);
  ds->info_.format = "tum";
  ds->info_.source = dir;
  ds->info_.name = fs::path(dir).lexically_normal().filename().string();
  ds->finalize();
  return ds;
}

}  // namespace monoscope
