// CARMEN logs: ODOM and TRUEPOS messages.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

namespace monoscope {

std::unique_ptr<Dataset> readCarmenLog(const std::string& path, const DatasetOptions& o) {
  namespace fs = std::filesystem;
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  auto ds = std::make_unique<MemoryDataset>();
  auto& warn = ds->warning_list;
  detail::TextTableOptions to;
  to.min_fields = 1;
  to.strict = o.data_strict;
  std::vector<TimedPose> odo;
  long odoFirstLine = 0, odoLastLine = 0;
  std::map<std::string, std::size_t> skipped;
  double prevT = 0, prevGt = 0;
  long prevLine = 0, prevGtLine = 0;
  const auto rows = detail::readTextTable(path, to, &warn);
  for (const auto& r : rows) {
    const std::string& type = r.fields[0];
    const bool isOdom = type == "ODOM", isTrue = type == "TRUEPOS";
    if (!isOdom && !isTrue) {
      ++skipped[type];
      continue;
    }
    // ODOM x y theta tv rv accel timestamp host logger_timestamp
    // TRUEPOS x y theta odom_x odom_y odom_theta timestamp host logger_timestamp
    const std::size_t need = 8;
    if (r.fields.size() < need || r.fields.size() > need + 2) {
      if (r.unterminated && r.fields.size() < need) {
        const std::string m = "truncated last line (" + type + " with " +
                              std::to_string(r.fields.size()) + " fields, no final newline)";
        if (o.data_strict) throw Error(fileLineMessage(path, r.line, m + "; refused (data_strict)"));
        warn.push_back(fileLineMessage(path, r.line, m + ": dropped"));
        break;
      }
      throw Error(fileLineMessage(path, r.line,
                                  "malformed " + type + " line: " +
                                      std::to_string(r.fields.size()) + " fields, expected " +
                                      std::to_string(need) + " to " + std::to_string(need + 2)));
    }
    const double x = detail::fieldNumber(path, r, 1, "x");
    const double y = detail::fieldNumber(path, r, 2, "y");
    const double th = detail::fieldNumber(path, r, 3, "theta");
    const double t = detail::fieldNumber(path, r, 7, "timestamp");
    if (isOdom) {
      detail::checkTimeOrder(path, r.line, t, prevT, prevLine, false);
      prevT = t;
      prevLine = r.line;
      if (!odo.empty() && odo.back().t == t) {
        warn.push_back(fileLineMessage(path, r.line, "ODOM repeats the previous timestamp: skipped"));
        continue;
      }
      if (!odoFirstLine) odoFirstLine = r.line;
      odoLastLine = r.line;
      odo.push_back({t, Pose2(x, y, betaFromTheta(th))});
    } else {
      detail::checkTimeOrder(path, r.line, t, prevGt, prevGtLine, false);
      prevGt = t;
      prevGtLine = r.line;
      if (!ds->ground_truth_track.empty() && ds->ground_truth_track.back().t == t) continue;
      ds->ground_truth_track.push_back({t, Pose2(x, y, betaFromTheta(th))});
    }
  }
  if (odo.empty()) throw Error(path + ": no ODOM lines (not a CARMEN log, or one without odometry)");
  for (const auto& [type, n] : skipped)
    warn.push_back(path + ": " + std::to_string(n) + " " + type + " lines skipped (not read)");

  if (o.data_frames == "rate" && odo.size() > 1) {
    const double period = 1.0 / o.data_frame_rate_hz;
    const double t0 = odo.front().t, t1 = odo.back().t;
    detail::checkFramesFromSpan(
        path, "lines " + std::to_string(odoFirstLine) + " and " + std::to_string(odoLastLine),
        std::floor((t1 - t0) / period) + 1.0, t0, t1, o.data_frame_rate_hz);
    const auto n = static_cast<std::size_t>(std::floor((t1 - t0) / period)) + 1;
    for (std::size_t k = 0; k < n; ++k) {
      Frame f;
      f.t = t0 + static_cast<double>(k) * period;
      f.odometry = *detail::interpolatePose(odo, f.t, 1e300);
      ds->frames.push_back(f);
    }
  } else {
    for (const auto& p : odo) {
      Frame f;
      f.t = p.t;
      f.odometry = p.pose;
      ds->frames.push_back(f);
    }
  }
  for (auto& f : ds->frames) f.ground_truth = detail::interpolatePose(ds->ground_truth_track, f.t, 0.5);

  ds->info_.format = "carmen";
  ds->info_.source = path;
  ds->info_.name = fs::path(path).filename().string();
  ds->finalize();
  return ds;
}

}  // namespace monoscope
