// The native log format (docs/log-format.md): reader and writer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/atomic_file.h"
#include "monoscope/error.h"

namespace monoscope {

namespace {

namespace fs = std::filesystem;

constexpr const char* kManifest = "manifest.txt";

struct Manifest {
  std::string path;
  std::map<std::string, std::pair<std::string, long>> kv;  // key -> (value, line)

  bool has(const std::string& k) const { return kv.count(k) != 0; }
  std::string text(const std::string& k, const std::string& dflt = "") const {
    auto it = kv.find(k);
    return it == kv.end() ? dflt : it->second.first;
  }
  double number(const std::string& k, double dflt) const {
    auto it = kv.find(k);
    if (it == kv.end()) return dflt;
    detail::TextRow r;
    r.line = it->second.second;
    r.fields = {it->second.first};
    return detail::fieldNumber(path, r, 0, k.c_str());
  }
  int integer(const std::string& k, int dflt) const {
    auto it = kv.find(k);
    if (it == kv.end()) return dflt;
    detail::TextRow r;
    r.line = it->second.second;
    r.fields = {it->second.first};
    const long long v = detail::fieldInteger(path, r, 0, k.c_str());
    if (v < -2147483647 || v > 2147483647)
      throw Error(fileLineMessage(path, r.line, k + " out of range"));
    return static_cast<int>(v);
  }
  long line(const std::string& k) const {
    auto it = kv.find(k);
    return it == kv.end() ? 0 : it->second.second;
  }
};

const std::set<std::string>& knownKeys() {
  static const std::set<std::string> k = {
      "format", "version", "name", "units", "camera_calibration", "camera_width",
      "camera_height", "camera_fx", "camera_fy", "camera_cx", "camera_cy", "camera_k1",
      "camera_k2", "camera_p1", "camera_p2", "camera_k3", "mount_height_m", "mount_pitch_rad",
      "mount_yaw_rad", "mount_forward_m", "bearing_fov_half_rad", "bearing_forward_m",
      "bearing_yaw_rad", "generator", "description"};
  return k;
}

Manifest readManifest(const std::string& path, std::vector<std::string>* warn) {
  Manifest m;
  m.path = path;
  detail::TextTableOptions to;
  to.min_fields = 2;
  to.strict = true;
  for (const auto& r : detail::readTextTable(path, to, warn)) {
    const std::string& key = r.fields[0];
    // The value is the rest of the line (names and descriptions may contain spaces).
    std::string value = r.fields[1];
    for (std::size_t i = 2; i < r.fields.size(); ++i) value += " " + r.fields[i];
    if (m.kv.count(key))
      throw Error(fileLineMessage(path, r.line,
                                  "key '" + key + "' repeats (first at line " +
                                      std::to_string(m.kv[key].second) + ")"));
    if (!knownKeys().count(key))
      warn->push_back(fileLineMessage(path, r.line, "unknown key '" + key + "' ignored"));
    m.kv[key] = {value, r.line};
  }
  if (m.text("format") != "monoscope-log")
    throw Error(fileLineMessage(path, m.line("format") ? m.line("format") : 1,
                                "not a Monoscope log manifest: expected 'format monoscope-log'"));
  const int version = m.integer("version", 1);
  if (version != 1)
    throw Error(fileLineMessage(path, m.line("version"),
                                "version " + std::to_string(version) +
                                    " is not supported (this build reads version 1)"));
  return m;
}

std::vector<TimedPose> readPoseFile(const std::string& path, const DatasetOptions& o,
                                    std::vector<std::string>* warn,
                                    std::vector<long>* lines = nullptr) {
  detail::TextTableOptions to;
  to.min_fields = to.max_fields = 4;
  to.strict = o.data_strict;
  std::vector<TimedPose> v;
  detail::TimeColumn timeColumn(path, true);
  for (const auto& r : detail::readTextTable(path, to, warn)) {
    const double t = timeColumn.read(r);
    v.push_back({t, Pose2(detail::fieldNumber(path, r, 1, "x"), detail::fieldNumber(path, r, 2, "y"),
                          wrapTwoPi(detail::fieldNumber(path, r, 3, "beta")))});
    if (lines) lines->push_back(r.line);
  }
  return v;
}

// The frame nearest to t among sorted times, or npos when farther than maxDiff.
std::size_t nearestWithin(const std::vector<double>& times, double t, double maxDiff) {
  auto it = std::lower_bound(times.begin(), times.end(), t);
  std::size_t best = static_cast<std::size_t>(-1);
  double bestD = maxDiff;
  if (it != times.end() && std::fabs(*it - t) <= bestD) {
    best = static_cast<std::size_t>(it - times.begin());
    bestD = std::fabs(*it - t);
  }
  if (it != times.begin() && std::fabs(*(it - 1) - t) <= bestD)
    best = static_cast<std::size_t>(it - times.begin()) - 1;
  return best;
}

std::string fmt(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

std::unique_ptr<Dataset> readNativeLog(const std::string& dir, const DatasetOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  if (!fs::is_directory(dir)) throw Error(dir + ": not a folder (a native log is a folder)");
  auto ds = std::make_unique<MemoryDataset>();
  auto& warn = ds->warning_list;
  const std::string mpath = detail::joinPath(dir, kManifest);
  const Manifest m = readManifest(mpath, &warn);

  ds->info_.format = "native";
  ds->info_.source = dir;
  ds->info_.name = m.text("name", fs::path(dir).lexically_normal().filename().string());
  ds->info_.units = m.text("units", "m rad s");
  if (ds->info_.units != "m rad s")
    throw Error(fileLineMessage(mpath, m.line("units"),
                                "units '" + ds->info_.units + "': only 'm rad s' is supported"));

  // Camera: a calibration file, or the camera_* keys.
  if (m.has("camera_calibration")) {
    ds->camera_ = PinholeCamera::readOpenCvCalibration(
        detail::joinPath(dir, m.text("camera_calibration")));
  } else if (m.has("camera_fx")) {
    PinholeCamera c;
    c.width = m.integer("camera_width", c.width);
    c.height = m.integer("camera_height", c.height);
    c.fx = m.number("camera_fx", c.fx);
    c.fy = m.number("camera_fy", c.fx);
    c.cx = m.number("camera_cx", 0.5 * (c.width - 1));
    c.cy = m.number("camera_cy", 0.5 * (c.height - 1));
    c.k1 = m.number("camera_k1", 0);
    c.k2 = m.number("camera_k2", 0);
    c.p1 = m.number("camera_p1", 0);
    c.p2 = m.number("camera_p2", 0);
    c.k3 = m.number("camera_k3", 0);
    if (!c.IsValid(&why)) throw Error(fileLineMessage(mpath, m.line("camera_fx"), why));
    ds->camera_ = c;
  }
  CameraMount mt;
  mt.height_m = m.number("mount_height_m", mt.height_m);
  mt.pitch_rad = m.number("mount_pitch_rad", mt.pitch_rad);
  mt.yaw_rad = m.number("mount_yaw_rad", mt.yaw_rad);
  mt.forward_m = m.number("mount_forward_m", mt.forward_m);
  if (!mt.IsValid(&why)) throw Error(mpath + ": " + why);
  ds->mount_ = mt;
  if (m.has("bearing_fov_half_rad")) {
    BearingSensor b;
    b.fov_half_rad = m.number("bearing_fov_half_rad", b.fov_half_rad);
    b.forward_m = m.number("bearing_forward_m", 0);
    b.yaw_rad = m.number("bearing_yaw_rad", 0);
    if (!b.IsValid(&why))
      throw Error(fileLineMessage(mpath, m.line("bearing_fov_half_rad"), why));
    ds->bearing_sensor = b;
  }

  // Frames: one per odometry line.
  const std::string opath = detail::joinPath(dir, "odometry.txt");
  const std::vector<TimedPose> odo = readPoseFile(opath, o, &warn);
  if (odo.empty()) throw Error(opath + ": no odometry lines (a log needs at least one frame)");
  std::vector<double> times;
  ds->frames.resize(odo.size());
  for (std::size_t k = 0; k < odo.size(); ++k) {
    ds->frames[k].t = odo[k].t;
    ds->frames[k].odometry = odo[k].pose;
    times.push_back(odo[k].t);
  }

  // Images: each line goes to the frame within data_max_time_diff_s.
  const std::string ipath = detail::joinPath(dir, "images.txt");
  long firstImageLine = 0;
  if (detail::fileExists(ipath)) {
    detail::TextTableOptions to;
    to.min_fields = 2;
    to.max_fields = 2;
    to.strict = o.data_strict;
    std::vector<long> lineOfFrame(times.size(), 0);
    detail::TimeColumn timeColumn(ipath, true);
    std::size_t dropped = 0;
    for (const auto& r : detail::readTextTable(ipath, to, &warn)) {
      const double t = timeColumn.read(r);
      const std::string img = detail::joinPath(dir, r.fields[1]);
      if (!detail::fileExists(img))
        throw Error(fileLineMessage(ipath, r.line, "image '" + r.fields[1] + "' not found (" + img + ")"));
      if (!cv::haveImageReader(img))
        throw Error(fileLineMessage(ipath, r.line,
                                    "image '" + r.fields[1] + "' is unreadable (not an image "
                                    "format OpenCV can decode)"));
      const std::size_t k = nearestWithin(times, t, o.data_max_time_diff_s);
      if (k == static_cast<std::size_t>(-1)) {
        ++dropped;
        warn.push_back(fileLineMessage(ipath, r.line,
                                       "no odometry within data_max_time_diff_s = " +
                                           fmt(o.data_max_time_diff_s) + " s: image dropped"));
        continue;
      }
      if (lineOfFrame[k])
        throw Error(fileLineMessage(ipath, r.line,
                                    "a second image for frame " + std::to_string(k) +
                                        " (t = " + fmt(times[k]) + "; the first is at line " +
                                        std::to_string(lineOfFrame[k]) + ")"));
      lineOfFrame[k] = r.line;
      ds->frames[k].image_path = img;
      if (firstImageLine == 0) firstImageLine = r.line;
    }
    (void)dropped;
  }

  // Ground truth, interpolated at frame times.
  const std::string gpath = detail::joinPath(dir, "groundtruth.txt");
  if (detail::fileExists(gpath)) {
    ds->ground_truth_track = readPoseFile(gpath, o, &warn);
    std::vector<double> gtTimes;
    gtTimes.reserve(ds->ground_truth_track.size());
    for (const auto& p : ds->ground_truth_track) gtTimes.push_back(p.t);
    for (auto& f : ds->frames) {
      // Interpolated between samples at most 0.5 s apart, else the nearest sample within
      // data_max_time_diff_s, else none.
      f.ground_truth = detail::interpolatePose(ds->ground_truth_track, f.t, 0.5);
      if (!f.ground_truth) {
        const std::size_t j = nearestWithin(gtTimes, f.t, o.data_max_time_diff_s);
        if (j != static_cast<std::size_t>(-1)) f.ground_truth = ds->ground_truth_track[j].pose;
      }
    }
  }

  // Bearing observations: t bearing_rad landmark_id [range_ref_m].
  const std::string bpath = detail::joinPath(dir, "bearings.txt");
  if (detail::fileExists(bpath)) {
    detail::TextTableOptions to;
    to.min_fields = 3;
    to.max_fields = 4;
    to.strict = o.data_strict;
    detail::TimeColumn timeColumn(bpath, false);
    for (const auto& r : detail::readTextTable(bpath, to, &warn)) {
      BearingObservation b;
      b.t = timeColumn.read(r);
      b.bearing_rad = detail::fieldNumber(bpath, r, 1, "bearing");
      if (std::fabs(b.bearing_rad) > kPi)
        throw Error(fileLineMessage(bpath, r.line, "bearing must be in [-pi, pi]"));
      const long long id = detail::fieldInteger(bpath, r, 2, "landmark id");
      if (id < -1 || id > 2147483647)
        throw Error(fileLineMessage(bpath, r.line, "landmark id must be -1 or in [0, 2^31)"));
      b.landmark_id = static_cast<int>(id);
      if (r.fields.size() > 3) b.range_ref_m = detail::fieldNumber(bpath, r, 3, "range");
      if (b.t < times.front() - o.data_max_time_diff_s || b.t > times.back() + o.data_max_time_diff_s) {
        warn.push_back(fileLineMessage(bpath, r.line,
                                       "observation outside the odometry's time span: dropped"));
        continue;
      }
      const std::size_t k = nearestWithin(times, b.t, 1e300);
      ds->frames[k].bearings.push_back(b);
    }
    if (!ds->bearing_sensor) ds->bearing_sensor = BearingSensor{};
  }

  const std::string lpath = detail::joinPath(dir, "landmarks.txt");
  if (detail::fileExists(lpath)) ds->landmark_map = LandmarkMap::read(lpath);

  // The manifest's camera must fit the images (checked on the first one).
  if (firstImageLine && ds->camera_)
    for (const Frame& f : ds->frames)
      if (f.hasImage()) {
        detail::checkImageSize(ipath, firstImageLine, f.image_path, *ds->camera_, true, &warn);
        break;
      }

  ds->finalize();
  return ds;
}

void writeNativeLog(const Dataset& d, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw Error(dir + ": cannot create the log folder");
  const fs::path root = fs::absolute(dir).lexically_normal();
  // Each file is written atomically (AtomicFile); the manifest last, so that a folder whose
  // writing failed half-way is never taken for a complete log.
  auto open = [&](const char* name) {
    auto file = std::make_shared<AtomicFile>(detail::joinPath(dir, name));
    return std::make_pair(file->get(), file);
  };
  auto close = [](const std::pair<std::FILE*, std::shared_ptr<AtomicFile>>& f) {
    f.second->commit();
  };
  // Remove the manifest and the optional files of an earlier log in the same folder, so they
  // cannot mix in.
  for (const char* n : {kManifest, "images.txt", "groundtruth.txt", "bearings.txt", "landmarks.txt"})
    fs::remove(detail::joinPath(dir, n), ec);

  {
    auto f = open("odometry.txt");
    std::fprintf(f.first, "# t x y beta (s, m, m, rad; beta = 0 faces +y, counter-clockwise)\n");
    for (std::size_t k = 0; k < d.size(); ++k) {
      const Frame& fr = d.frame(k);
      std::fprintf(f.first, "%s %s %s %s\n", fmt(fr.t).c_str(), fmt(fr.odometry.x).c_str(),
                   fmt(fr.odometry.y).c_str(), fmt(fr.odometry.beta).c_str());
    }
    close(f);
  }
  bool anyImage = false, anyBearing = false;
  for (std::size_t k = 0; k < d.size(); ++k) {
    anyImage |= d.frame(k).hasImage();
    anyBearing |= !d.frame(k).bearings.empty();
  }
  if (anyImage) {
    auto f = open("images.txt");
    std::fprintf(f.first, "# t path (relative to this folder, or absolute)\n");
    for (std::size_t k = 0; k < d.size(); ++k) {
      const Frame& fr = d.frame(k);
      if (!fr.hasImage()) continue;
      std::string imagePath = fr.image_path;
      if (!detail::fileExists(imagePath)) {
        // An image that is no file (a ROS bag's message): written as images/NNNNNN.png.
        char name[32];
        std::snprintf(name, sizeof name, "images/%06zu.png", k);
        imagePath = detail::joinPath(dir, name);
        fs::create_directories(fs::path(imagePath).parent_path(), ec);
        std::vector<std::uint8_t> png;
        if (!cv::imencode(".png", d.image(k), png)) throw Error(imagePath + ": cannot encode image");
        writeFileAtomic(imagePath, std::string(png.begin(), png.end()));
      }
      const fs::path abs = fs::absolute(imagePath).lexically_normal();
      const fs::path rel = abs.lexically_relative(root);
      std::string p = (!rel.empty() && *rel.begin() != "..") ? rel.string() : abs.string();
      if (p.find_first_of(" \t") != std::string::npos)
        throw Error(imagePath + ": image paths with spaces cannot be written to images.txt");
      std::fprintf(f.first, "%s %s\n", fmt(fr.t).c_str(), p.c_str());
    }
    close(f);
  }
  const auto& gt = d.groundTruthTrack();
  if (!gt.empty() || d.info().has_ground_truth) {
    auto f = open("groundtruth.txt");
    std::fprintf(f.first, "# t x y beta (s, m, m, rad)\n");
    if (!gt.empty()) {
      for (const auto& p : gt)
        std::fprintf(f.first, "%s %s %s %s\n", fmt(p.t).c_str(), fmt(p.pose.x).c_str(),
                     fmt(p.pose.y).c_str(), fmt(p.pose.beta).c_str());
    } else {
      for (const auto& p : d.groundTruthAtFrames())
        std::fprintf(f.first, "%s %s %s %s\n", fmt(p.t).c_str(), fmt(p.pose.x).c_str(),
                     fmt(p.pose.y).c_str(), fmt(p.pose.beta).c_str());
    }
    close(f);
  }
  if (anyBearing) {
    auto f = open("bearings.txt");
    std::fprintf(f.first, "# t bearing_rad landmark_id [range_ref_m] (range for reference only)\n");
    for (std::size_t k = 0; k < d.size(); ++k)
      for (const auto& b : d.frame(k).bearings) {
        std::fprintf(f.first, "%s %s %d", fmt(b.t).c_str(), fmt(b.bearing_rad).c_str(),
                     b.landmark_id);
        if (std::isfinite(b.range_ref_m)) std::fprintf(f.first, " %s", fmt(b.range_ref_m).c_str());
        std::fputc('\n', f.first);
      }
    close(f);
  }
  if (d.landmarks()) d.landmarks()->write(detail::joinPath(dir, "landmarks.txt"));
  {
    auto f = open(kManifest);
    std::fprintf(f.first, "# Monoscope native log (docs/log-format.md)\nformat monoscope-log\nversion 1\n");
    std::fprintf(f.first, "name %s\nunits m rad s\n", d.info().name.c_str());
    if (d.camera()) {
      const auto& c = *d.camera();
      std::fprintf(f.first, "camera_width %d\ncamera_height %d\n", c.width, c.height);
      std::fprintf(f.first, "camera_fx %s\ncamera_fy %s\ncamera_cx %s\ncamera_cy %s\n",
                   fmt(c.fx).c_str(), fmt(c.fy).c_str(), fmt(c.cx).c_str(), fmt(c.cy).c_str());
      std::fprintf(f.first, "camera_k1 %s\ncamera_k2 %s\ncamera_p1 %s\ncamera_p2 %s\ncamera_k3 %s\n",
                   fmt(c.k1).c_str(), fmt(c.k2).c_str(), fmt(c.p1).c_str(), fmt(c.p2).c_str(),
                   fmt(c.k3).c_str());
    }
    const auto& mt = d.mount();
    std::fprintf(f.first, "mount_height_m %s\nmount_pitch_rad %s\nmount_yaw_rad %s\nmount_forward_m %s\n",
                 fmt(mt.height_m).c_str(), fmt(mt.pitch_rad).c_str(), fmt(mt.yaw_rad).c_str(),
                 fmt(mt.forward_m).c_str());
    if (d.bearingSensor()) {
      const auto& b = *d.bearingSensor();
      std::fprintf(f.first, "bearing_fov_half_rad %s\nbearing_forward_m %s\nbearing_yaw_rad %s\n",
                   fmt(b.fov_half_rad).c_str(), fmt(b.forward_m).c_str(), fmt(b.yaw_rad).c_str());
    }
    close(f);
  }
}

}  // namespace monoscope
