// KITTI raw drives (Geiger, Lenz, Stiller, Urtasun, "Vision meets Robotics: The KITTI
// Dataset", IJRR 2013): a drive folder with image_0N/data/*.png + timestamps.txt, oxts/data/*.txt
// + timestamps.txt, and the calibration files in it or in its parent (the date folder).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "dataset/kitti_calib.h"
#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

namespace monoscope {

namespace {

// Days from 1970-01-01 to y-m-d (proleptic Gregorian; Howard Hinnant's days_from_civil).
long long daysFromCivil(long long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long long>(doe) - 719468;
}

// "YYYY-MM-DD HH:MM:SS.fffffffff" -> Unix seconds; throws Error naming file and line.
double parseStamp(const std::string& path, const detail::TextRow& r) {
  if (r.fields.size() != 2)
    throw Error(fileLineMessage(path, r.line, "expected 'YYYY-MM-DD HH:MM:SS.fraction'"));
  int y, mo, d, h, mi;
  double s;
  char tail;
  if (std::sscanf(r.fields[0].c_str(), "%d-%d-%d%c", &y, &mo, &d, &tail) != 3 ||
      std::sscanf(r.fields[1].c_str(), "%d:%d:%lf%c", &h, &mi, &s, &tail) != 3 || mo < 1 ||
      mo > 12 || d < 1 || d > 31 || h < 0 || h > 23 || mi < 0 || mi > 59 || !(s >= 0) || s >= 61)
    throw Error(fileLineMessage(path, r.line, "timestamp '" + r.fields[0] + " " + r.fields[1] +
                                                  "' is not 'YYYY-MM-DD HH:MM:SS.fraction'"));
  return static_cast<double>(daysFromCivil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d))) *
             86400.0 + h * 3600.0 + mi * 60.0 + s;
}

std::vector<double> readStamps(const std::string& path, const DatasetOptions& o,
                               std::vector<std::string>* warn) {
  detail::TextTableOptions to;
  to.min_fields = to.max_fields = 2;
  to.strict = o.data_strict;
  std::vector<double> t;
  double prev = 0;
  long prevLine = 0;
  for (const auto& r : detail::readTextTable(path, to, warn)) {
    const double v = parseStamp(path, r);
    detail::checkTimeOrder(path, r.line, v, prev, prevLine, true);
    prev = v;
    prevLine = r.line;
    t.push_back(v);
  }
  return t;
}

std::string indexName(std::size_t k, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010zu%s", k, ext);
  return buf;
}

// The OXTS fields Monoscope uses (of the 30 per line).
struct Oxts {
  double lat = 0, lon = 0, yaw = 0;  // deg, deg, rad (0 = east, counter-clockwise)
  double vf = 0;                     // forward velocity, m/s
  double wu = 0;                     // rotation rate about the upward axis, rad/s
};

}  // namespace

std::unique_ptr<Dataset> readKittiRaw(const std::string& dirIn, const DatasetOptions& o) {
  namespace fs = std::filesystem;
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  fs::path dir = fs::path(dirIn).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  if (!fs::is_directory(dir)) throw Error(dirIn + ": not a folder (a KITTI raw drive is a folder)");
  auto ds = std::make_unique<MemoryDataset>();
  auto& warn = ds->warning_list;

  // The camera: the first of image_00 (left grey) .. image_03 present.
  int cam = -1;
  for (int c = 0; c < 4 && cam < 0; ++c)
    if (fs::is_directory(dir / ("image_0" + std::to_string(c)) / "data")) cam = c;
  if (cam < 0) throw Error(dir.string() + ": no image_00..image_03/data folder");
  const fs::path camDir = dir / ("image_0" + std::to_string(cam));
  const std::string tpath = (camDir / "timestamps.txt").string();
  const std::vector<double> times = readStamps(tpath, o, &warn);
  if (times.empty()) throw Error(tpath + ": no frames");

  // OXTS: one file per sample, oxts/data/%010d.txt, times in oxts/timestamps.txt.
  const std::string otpath = (dir / "oxts" / "timestamps.txt").string();
  const std::vector<double> otimes = readStamps(otpath, o, &warn);
  std::vector<Oxts> ox(otimes.size());
  for (std::size_t i = 0; i < otimes.size(); ++i) {
    const std::string p = (dir / "oxts" / "data" / indexName(i, ".txt")).string();
    detail::TextTableOptions to;
    to.min_fields = to.max_fields = 30;
    to.strict = true;
    const auto rows = detail::readTextTable(p, to, &warn);
    if (rows.size() != 1) throw Error(p + ": expected one line of 30 OXTS values");
    ox[i].lat = detail::fieldNumber(p, rows[0], 0, "lat");
    ox[i].lon = detail::fieldNumber(p, rows[0], 1, "lon");
    ox[i].yaw = detail::fieldNumber(p, rows[0], 5, "yaw");
    ox[i].vf = detail::fieldNumber(p, rows[0], 8, "vf");
    ox[i].wu = detail::fieldNumber(p, rows[0], 22, "wu");
    if (std::fabs(ox[i].lat) > 89.0)
      throw Error(fileLineMessage(p, rows[0].line, "lat must be in [-89, 89] degrees"));
  }
  if (ox.empty()) throw Error(otpath + ": no OXTS samples");

  // Truth: the OXTS pose, Mercator-projected with the scale of the first latitude (KITTI's
  // devkit convertOxtsToPose), relative to the first sample; heading yaw (0 = east) ->
  // beta = yaw - pi/2 (0 = north = +y).
  constexpr double kEarth = 6378137.0, kDeg = M_PI / 180.0;
  const double scale = std::cos(ox[0].lat * kDeg);
  auto mercator = [&](const Oxts& s) {
    return Eigen::Vector2d(scale * kEarth * s.lon * kDeg,
                           scale * kEarth * std::log(std::tan(M_PI / 4 + s.lat * kDeg / 2)));
  };
  const Eigen::Vector2d origin = mercator(ox[0]);
  for (std::size_t k = 0; k < times.size(); ++k) {
    Frame f;
    f.t = times[k];
    f.image_path = (camDir / "data" / indexName(k, ".png")).string();
    if (!detail::fileExists(f.image_path))
      throw Error(fileLineMessage(tpath, static_cast<long>(k) + 1,
                                  "frame " + std::to_string(k) + "'s image " + f.image_path +
                                      " not found"));
    ds->frames.push_back(std::move(f));
  }
  // Each frame's OXTS sample: the nearest in time, within data_max_time_diff_s (sync drives:
  // the same index).
  std::vector<long> sample(ds->frames.size(), -1);
  for (std::size_t k = 0; k < ds->frames.size(); ++k) {
    const double t = ds->frames[k].t;
    auto it = std::lower_bound(otimes.begin(), otimes.end(), t);
    std::size_t j = it == otimes.end() ? otimes.size() - 1 : static_cast<std::size_t>(it - otimes.begin());
    if (j > 0 && std::fabs(otimes[j - 1] - t) < std::fabs(otimes[j] - t)) --j;
    if (std::fabs(otimes[j] - t) <= o.data_max_time_diff_s) sample[k] = static_cast<long>(j);
  }
  if (sample[0] < 0)
    throw Error(otpath + ": no OXTS sample within data_max_time_diff_s of the first frame (" +
                tpath + ")");
  std::size_t dropped = 0;
  for (std::size_t k = 0; k < ds->frames.size(); ++k) {
    if (sample[k] < 0) {
      ++dropped;
      continue;
    }
    const Oxts& s = ox[static_cast<std::size_t>(sample[k])];
    const Eigen::Vector2d p = mercator(s) - origin;
    const Pose2 g(p.x(), p.y(), wrapTwoPi(s.yaw - M_PI / 2));
    ds->frames[k].ground_truth = g;
    ds->ground_truth_track.push_back({ds->frames[k].t, g});
  }
  if (dropped)
    warn.push_back(otpath + ": " + std::to_string(dropped) +
                   " frames without an OXTS sample within data_max_time_diff_s: no ground truth "
                   "there, odometry held");

  // Odometry: the OXTS forward velocity and yaw rate (the nearest a car has to wheel
  // odometry), each step the mean of the two samples around it, integrated exactly along a
  // circular arc, from the first ground-truth pose.
  Pose2 odo = *ds->frames[0].ground_truth;
  ds->frames[0].odometry = odo;
  long last = sample[0];
  double lastT = ds->frames[0].t;
  for (std::size_t k = 1; k < ds->frames.size(); ++k) {
    if (sample[k] >= 0) {
      const Oxts& a = ox[static_cast<std::size_t>(last)];
      const Oxts& b = ox[static_cast<std::size_t>(sample[k])];
      const double dt = ds->frames[k].t - lastT;
      const double v = 0.5 * (a.vf + b.vf), w = 0.5 * (a.wu + b.wu);
      const double th = w * dt, d = v * dt;
      double fwd = d, side = 0;
      if (std::fabs(th) > 1e-9) {
        fwd = d / th * std::sin(th);
        side = -d / th * (1 - std::cos(th));  // a left turn moves the car to its left
      }
      odo = odo.compose(side, fwd, th);
      last = sample[k];
      lastT = ds->frames[k].t;
    }
    ds->frames[k].odometry = odo;
  }
  ds->info_.odometry_source = "OXTS forward velocity vf and yaw rate wu, integrated per frame";

  // Camera: P_rect_0N / S_rect_0N of calib_cam_to_cam.txt (in the drive folder or its parent).
  fs::path cpath = dir / "calib_cam_to_cam.txt";
  if (!fs::exists(cpath)) cpath = dir.parent_path() / "calib_cam_to_cam.txt";
  const detail::KittiCalibFile calib = detail::KittiCalibFile::read(cpath.string());
  const std::string n = "0" + std::to_string(cam);
  const std::vector<double> S = calib.numbers("S_rect_" + n, 2);
  if (!(S[0] >= 1 && S[1] >= 1 && S[0] <= 1e5 && S[1] <= 1e5))
    throw Error(fileLineMessage(cpath.string(), calib.line("S_rect_" + n),
                                "S_rect_" + n + " must be a positive image size"));
  ds->camera_ = calib.cameraFromProjection("P_rect_" + n, static_cast<int>(S[0]),
                                           static_cast<int>(S[1]));
  CameraMount m;
  m.height_m = o.data_camera_height_m;
  m.pitch_rad = o.data_camera_pitch_rad;
  ds->mount_ = m;
  warn.push_back(dir.string() + ": the planar pose is the OXTS unit's; the camera's offset from "
                                "it is not modelled (mount forward 0)");

  ds->info_.format = "kitti-raw";
  ds->info_.source = dir.string();
  ds->info_.name = "KITTI raw " + dir.filename().string() + " camera " + std::to_string(cam);
  ds->finalize();
  return ds;
}

}  // namespace monoscope
