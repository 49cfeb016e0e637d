// The figures of a finished sweep run, read from what its subcommand already writes: the
// summary line it prints and its output files. Kept here, outside the commands, so a command
// prints what its users read and the sweep follows it.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "monoscope/sweep.h"

namespace monoscope {
namespace {

const std::string kNum = R"(([-+]?(?:[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?|nan|-?inf)))";

// pattern: a regex with the placeholders N (one number each); names: one per number.
void grab(const std::string& text, const std::string& pattern,
          const std::vector<std::string>& names, std::map<std::string, double>* out) {
  std::string re;
  for (std::size_t i = 0; i < pattern.size(); ++i) re += pattern[i] == '@' ? kNum : std::string(1, pattern[i]);
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(re))) return;
  for (std::size_t i = 0; i < names.size() && i + 1 < m.size(); ++i)
    (*out)[names[i]] = std::strtod(m[i + 1].str().c_str(), nullptr);
}

// localize's frames.csv: the error per frame, the RMSE and, for global localization, the
// lock-on (the first frame from which the error stays below 0.3 m for 10 s, as in
// eval/eval_localization.sh) and the RMSE from there on.
void localizeFrames(const std::string& path, bool global, std::map<std::string, double>* out) {
  std::ifstream f(path);
  std::string line;
  if (!f || !std::getline(f, line)) return;
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) head.push_back(c);
  }
  const auto col = [&](const char* n) {
    return static_cast<int>(std::find(head.begin(), head.end(), n) - head.begin());
  };
  const int ct = col("t"), ce = col("error_m");
  if (ct >= int(head.size()) || ce >= int(head.size())) return;
  std::vector<double> t, e;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string c;
    double tv = std::nan(""), ev = std::nan("");
    for (int i = 0; std::getline(ss, c, ','); ++i) {
      if (i == ct) tv = std::strtod(c.c_str(), nullptr);
      if (i == ce) ev = std::strtod(c.c_str(), nullptr);
    }
    t.push_back(tv);
    e.push_back(ev);
  }
  const auto rmse = [&](std::size_t from) {
    double s = 0;
    std::size_t n = 0;
    for (std::size_t i = from; i < e.size(); ++i)
      if (!std::isnan(e[i])) s += e[i] * e[i], ++n;
    return n ? std::sqrt(s / double(n)) : std::nan("");
  };
  (*out)["rmse_m"] = rmse(0);
  (*out)["frames"] = double(e.size());
  if (!global) return;
  const double thr = 0.3, hold = 10.0;
  std::size_t k = 0;
  long lock = -1;
  while (k < t.size() && lock < 0) {
    if (!(e[k] < thr)) {
      ++k;
      continue;
    }
    std::size_t j = k;
    while (j < t.size() && e[j] < thr) {
      if (t[j] - t[k] >= hold) {
        lock = long(k);
        break;
      }
      ++j;
    }
    k = j;
  }
  (*out)["lock_s"] = lock >= 0 ? t[std::size_t(lock)] - t[0] : std::nan("");
  (*out)["locked"] = lock >= 0 ? 1.0 : 0.0;
  (*out)["rmse_after_lock_m"] = lock >= 0 ? rmse(std::size_t(lock)) : std::nan("");
}

// odometry's odometry_correction.csv: the range of the online estimate from 30 s after the
// first frame on (the acceptance of docs/odometry.md is checked at every frame from 30 s).
void odometryFrames(const std::string& path, std::map<std::string, double>* out) {
  std::ifstream f(path);
  std::string line;
  if (!f || !std::getline(f, line) || line.rfind("t,turn_scale,drift_rad_per_m", 0) != 0) return;
  double t0 = std::nan("");
  double smin = INFINITY, smax = -INFINITY, dmin = INFINITY, dmax = -INFINITY;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string c[3];
    for (auto& x : c) std::getline(ss, x, ',');
    const double t = std::strtod(c[0].c_str(), nullptr);
    if (std::isnan(t0)) t0 = t;
    if (t - t0 < 30.0) continue;
    const double s = std::strtod(c[1].c_str(), nullptr), d = std::strtod(c[2].c_str(), nullptr);
    smin = std::min(smin, s), smax = std::max(smax, s), dmin = std::min(dmin, d), dmax = std::max(dmax, d);
  }
  if (!(smin <= smax)) return;  // no frame from 30 s on
  (*out)["turn_scale_min_30s"] = smin;
  (*out)["turn_scale_max_30s"] = smax;
  (*out)["drift_min_30s"] = dmin;
  (*out)["drift_max_30s"] = dmax;
}

}  // namespace

std::map<std::string, double> extractSweepFigures(const std::string& sub,
                                                  const std::vector<std::string>& args,
                                                  const std::string& text,
                                                  const std::string& outDir) {
  std::map<std::string, double> f;
  namespace fs = std::filesystem;
  if (sub == "localize") {
    const bool global = std::find(args.begin(), args.end(), "--global") != args.end();
    localizeFrames((fs::path(outDir) / "frames.csv").string(), global, &f);
    grab(text, "matching the log's ids @", {"assoc_id_fraction"}, &f);
    grab(text, "within 3 px of the truth's projection @", {"assoc_px_fraction"}, &f);
  } else if (sub == "slam") {
    grab(text, "frames @  landmarks @  log evidence @", {"frames", "landmarks", "log_evidence"}, &f);
    grab(text, "ATE RMSE aligned: best @ m, mean @ m", {"ate_best_m", "ate_mean_m"}, &f);
    grab(text, "path @ m \\(ATE @% of it\\)", {"path_m", "ate_percent"}, &f);
    grab(text, "landmark error median @ m", {"landmark_median_m"}, &f);
    grab(text, "refined \\(slam_refine\\): ATE @ m \\(@% of the path\\), map median @ m",
         {"refined_ate_m", "refined_ate_percent", "refined_map_median_m"}, &f);
    grab(text, "smoothed \\(temper [^)]*\\): ATE @ m, (?:map|landmark error) median @ m",
         {"smoothed_ate_m", "smoothed_landmark_median_m"}, &f);
  } else if (sub == "odometry") {
    grab(text, "online turn_scale @ drift_rad_per_m @", {"online_turn_scale", "online_drift_rad_per_m"}, &f);
    grab(text, "fit turn_scale @ drift_rad_per_m @", {"fit_turn_scale", "fit_drift_rad_per_m"}, &f);
    grab(text, "online/fit @", {"online_over_fit"}, &f);
    odometryFrames((fs::path(outDir) / "odometry_correction.csv").string(), &f);
  } else if (sub == "match") {
    grab(text, "precision @ recall @ \\(correct @, returned @, possible @",
         {"precision", "recall", "correct", "returned", "possible"}, &f);
  }
  return f;
}

}  // namespace monoscope
