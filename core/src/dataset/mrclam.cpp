// UTIAS MRCLAM reader (Leung et al., IJRR 2011). See dataset.h and docs/log-format.md.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

namespace monoscope {

namespace {

struct OdomSample {
  double t, v, w;
};

// Advances a pose by a constant (v, omega) command for dt seconds along the exact circular arc.
Pose2 advance(const Pose2& p, double v, double w, double dt) {
  if (dt <= 0.0) return p;
  const double b0 = p.beta, db = w * dt;
  double x = p.x, y = p.y;
  if (std::fabs(db) < 1e-9) {
    // Straight (second-order accurate in the tiny rotation).
    const double bm = b0 + 0.5 * db;
    x -= v * dt * std::sin(bm);
    y += v * dt * std::cos(bm);
  } else {
    const double r = v / w;
    x += r * (std::cos(b0 + db) - std::cos(b0));
    y += r * (std::sin(b0 + db) - std::sin(b0));
  }
  return {x, y, wrapTwoPi(b0 + db)};
}

}  // namespace

std::unique_ptr<Dataset> readMrclam(const std::string& dir, int robot, const DatasetOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  if (robot < 1 || robot > 5)
    throw Error("MRCLAM: robot " + std::to_string(robot) + ": must be 1..5 (parameter data_robot)");
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw Error(dir + ": not a folder (MRCLAM dataset expected)");

  auto ds = std::make_unique<MemoryDataset>();
  auto& warn = ds->warning_list;
  const std::string rn = "Robot" + std::to_string(robot);
  const std::string barcodesPath = detail::joinPath(dir, "Barcodes.dat");
  const std::string lmPath = detail::joinPath(dir, "Landmark_Groundtruth.dat");
  const std::string gtPath = detail::joinPath(dir, rn + "_Groundtruth.dat");
  const std::string odoPath = detail::joinPath(dir, rn + "_Odometry.dat");
  const std::string measPath = detail::joinPath(dir, rn + "_Measurement.dat");

  detail::TextTableOptions to;
  to.strict = o.data_strict;

  // Barcodes: subject -> barcode.
  std::map<int, int> subjectOfBarcode, barcodeOfSubject;
  to.min_fields = to.max_fields = 2;
  for (const auto& r : detail::readTextTable(barcodesPath, to, &warn)) {
    const int subject = detail::fieldInt(barcodesPath, r, 0, "subject");
    const int code = detail::fieldInt(barcodesPath, r, 1, "barcode");
    if (subjectOfBarcode.count(code))
      throw Error(fileLineMessage(barcodesPath, r.line,
                                  "barcode " + std::to_string(code) + " listed twice"));
    subjectOfBarcode[code] = subject;
    barcodeOfSubject[subject] = code;
  }

  // Landmark map (subjects 6..20).
  LandmarkMap map;
  to.min_fields = to.max_fields = 5;
  for (const auto& r : detail::readTextTable(lmPath, to, &warn)) {
    Landmark l;
    l.id = detail::fieldInt(lmPath, r, 0, "subject");
    l.position = {detail::fieldNumber(lmPath, r, 1, "x"), detail::fieldNumber(lmPath, r, 2, "y"),
                  0.0};
    l.has_height = false;
    l.position_sd = {detail::fieldNumber(lmPath, r, 3, "x std-dev"),
                     detail::fieldNumber(lmPath, r, 4, "y std-dev"), 0.0};
    auto it = barcodeOfSubject.find(l.id);
    l.barcode = it == barcodeOfSubject.end() ? -1 : it->second;
    if (map.find(l.id))
      throw Error(fileLineMessage(lmPath, r.line,
                                  "landmark subject " + std::to_string(l.id) + " listed twice"));
    map.landmarks.push_back(l);
    std::sort(map.landmarks.begin(), map.landmarks.end(),
              [](const Landmark& a, const Landmark& b) { return a.id < b.id; });
  }

  // Ground truth: theta (x-axis based) -> beta = theta - pi/2.
  to.min_fields = to.max_fields = 4;
  {
    detail::TimeColumn timeColumn(gtPath, false);
    for (const auto& r : detail::readTextTable(gtPath, to, &warn)) {
      const double t = timeColumn.read(r);
      const double x = detail::fieldNumber(gtPath, r, 1, "x");
      const double y = detail::fieldNumber(gtPath, r, 2, "y");
      const double th = detail::fieldNumber(gtPath, r, 3, "orientation");
      ds->ground_truth_track.push_back({t, Pose2(x, y, betaFromTheta(th))});
    }
  }

  // Odometry: commanded (v, omega), held until the next sample.
  std::vector<OdomSample> odo;
  long odoFirstLine = 0, odoLastLine = 0;
  to.min_fields = to.max_fields = 3;
  {
    detail::TimeColumn timeColumn(odoPath, false);
    for (const auto& r : detail::readTextTable(odoPath, to, &warn)) {
      const double t = timeColumn.read(r);
      if (!odoFirstLine) odoFirstLine = r.line;
      odoLastLine = r.line;
      odo.push_back({t, detail::fieldNumber(odoPath, r, 1, "forward velocity"),
                     detail::fieldNumber(odoPath, r, 2, "angular velocity")});
    }
  }
  if (odo.size() < 2) throw Error(odoPath + ": fewer than two odometry samples");

  // Measurements.
  std::vector<BearingObservation> obs;
  to.min_fields = to.max_fields = 4;
  {
    detail::TimeColumn timeColumn(measPath, false);
    std::size_t unknown = 0;
    for (const auto& r : detail::readTextTable(measPath, to, &warn)) {
      const double t = timeColumn.read(r);
      const int code = detail::fieldInt(measPath, r, 1, "barcode");
      const double range = detail::fieldNumber(measPath, r, 2, "range");
      const double bearing = detail::fieldNumber(measPath, r, 3, "bearing");
      auto it = subjectOfBarcode.find(code);
      if (it == subjectOfBarcode.end()) {
        ++unknown;
        warn.push_back(fileLineMessage(measPath, r.line,
                                       "barcode " + std::to_string(code) +
                                           " is not in Barcodes.dat (a misread): dropped"));
        continue;
      }
      BearingObservation b;
      b.t = t;
      b.bearing_rad = wrapPi(bearing);
      b.barcode = code;
      b.subject = it->second;
      b.landmark_id = map.find(it->second) ? it->second : -1;
      b.range_ref_m = range;
      obs.push_back(b);
    }
  }

  // Integrate the odometry from the ground-truth pose at the first odometry time.
  const double t0 = odo.front().t, t1 = odo.back().t;
  Pose2 start(0, 0, 0);
  if (!ds->ground_truth_track.empty())
    start = detail::interpolatePose(ds->ground_truth_track, t0, 1e300).value_or(
        ds->ground_truth_track.front().pose);
  std::vector<Pose2> odoPose(odo.size());
  odoPose[0] = start;
  for (std::size_t i = 1; i < odo.size(); ++i)
    odoPose[i] = advance(odoPose[i - 1], odo[i - 1].v, odo[i - 1].w, odo[i].t - odo[i - 1].t);
  auto odomAt = [&](double t) {
    auto it = std::upper_bound(odo.begin(), odo.end(), t,
                               [](double v, const OdomSample& s) { return v < s.t; });
    if (it == odo.begin()) return odoPose[0];
    const std::size_t i = static_cast<std::size_t>(it - odo.begin()) - 1;
    return advance(odoPose[i], odo[i].v, odo[i].w, t - odo[i].t);
  };

  // Observations outside the odometry's span have no pose: dropped.
  std::size_t outside = 0;
  obs.erase(std::remove_if(obs.begin(), obs.end(),
                           [&](const BearingObservation& b) {
                             const bool out = b.t < t0 || b.t > t1;
                             outside += out ? 1 : 0;
                             return out;
                           }),
            obs.end());
  if (outside)
    warn.push_back(measPath + ": " + std::to_string(outside) +
                   " observations outside the odometry's time span dropped");

  // Frame times and the observations' frames.
  const double period = 1.0 / o.data_frame_rate_hz;
  // Both modes make at most span / period frames plus one per burst of observations: checked
  // against the limit before anything is allocated.
  detail::checkFramesFromSpan(
      odoPath, "lines " + std::to_string(odoFirstLine) + " and " + std::to_string(odoLastLine),
      (t1 - t0) / period + static_cast<double>(obs.size()) + 2.0, t0, t1, o.data_frame_rate_hz);
  std::vector<double> times;
  std::vector<std::vector<BearingObservation>> frameObs;
  if (o.data_frames == "rate") {
    const auto n = static_cast<std::size_t>(std::floor((t1 - t0) / period)) + 1;
    for (std::size_t k = 0; k < n; ++k) times.push_back(t0 + static_cast<double>(k) * period);
    frameObs.resize(times.size());
    for (const auto& b : obs) {
      const auto k = static_cast<std::size_t>(std::lround((b.t - t0) / period));
      frameObs[std::min(k, times.size() - 1)].push_back(b);
    }
  } else {
    // Bursts: consecutive observations within data_group_s of the burst's first.
    std::vector<double> burstT;
    std::vector<std::vector<BearingObservation>> burstObs;
    for (const auto& b : obs) {
      if (burstT.empty() || b.t - burstT.back() > o.data_group_s) {
        burstT.push_back(b.t);
        burstObs.emplace_back();
      }
      burstObs.back().push_back(b);
    }
    // Fill gaps (including before the first and after the last burst) with odometry-only
    // frames, evenly spaced, so no gap exceeds the period.
    auto fill = [&](double a, double b) {  // strictly between a and b
      const double g = b - a;
      if (g <= period) return;
      const auto m = static_cast<std::size_t>(std::ceil(g / period)) - 1;
      for (std::size_t j = 1; j <= m; ++j) {
        times.push_back(a + g * static_cast<double>(j) / static_cast<double>(m + 1));
        frameObs.emplace_back();
      }
    };
    times.push_back(t0);
    frameObs.emplace_back();
    double last = t0;
    for (std::size_t i = 0; i < burstT.size(); ++i) {
      if (burstT[i] <= last) {  // a burst at exactly t0 joins the first frame
        for (auto& b : burstObs[i]) frameObs.back().push_back(b);
        continue;
      }
      fill(last, burstT[i]);
      times.push_back(burstT[i]);
      frameObs.push_back(std::move(burstObs[i]));
      last = burstT[i];
    }
    if (t1 > last) {
      fill(last, t1);
      times.push_back(t1);
      frameObs.emplace_back();
    }
  }

  ds->frames.resize(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    Frame& f = ds->frames[k];
    f.t = times[k];
    f.odometry = odomAt(times[k]);
    f.bearings = std::move(frameObs[k]);
    f.ground_truth = detail::interpolatePose(ds->ground_truth_track, times[k], 0.5);
  }

  ds->info_.name = fs::path(dir).lexically_normal().filename().string();
  if (ds->info_.name.empty()) ds->info_.name = fs::path(dir).parent_path().filename().string();
  ds->info_.name += " robot " + std::to_string(robot);
  ds->info_.format = "mrclam";
  ds->info_.source = dir;
  ds->info_.units = "m rad s (Unix time)";
  BearingSensor bs;
  bs.fov_half_rad = 0.6;
  ds->bearing_sensor = bs;
  ds->mount_ = CameraMount{};
  ds->landmark_map = std::move(map);
  ds->finalize();
  return ds;
}

}  // namespace monoscope
