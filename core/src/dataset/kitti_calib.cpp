#include "dataset/kitti_calib.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "monoscope/error.h"

namespace monoscope::detail {

KittiCalibFile KittiCalibFile::read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open KITTI calibration (no such file or not readable)");
  KittiCalibFile f;
  f.path_ = path;
  std::string s;
  long line = 0;
  while (std::getline(in, s)) {
    ++line;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    if (s.find_first_not_of(" \t") == std::string::npos) continue;
    const std::size_t colon = s.find(':');
    if (colon == std::string::npos || colon == 0)
      throw Error(fileLineMessage(path, line, "expected 'KEY: values' (e.g. 'P0: 12 numbers')"));
    std::string key = s.substr(0, colon);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    if (key.empty() || key.find_first_of(" \t") != std::string::npos)
      throw Error(fileLineMessage(path, line, "malformed key '" + key + "'"));
    Entry e;
    e.line = line;
    std::istringstream vs(s.substr(colon + 1));
    std::string v;
    while (vs >> v) e.values.push_back(v);
    if (f.entries_.count(key))
      throw Error(fileLineMessage(path, line, "key '" + key + "' appears twice (first at line " +
                                                  std::to_string(f.entries_[key].line) + ")"));
    f.entries_[key] = std::move(e);
  }
  if (in.bad()) throw Error(path + ": read error");
  return f;
}

long KittiCalibFile::line(const std::string& key) const {
  auto it = entries_.find(key);
  return it == entries_.end() ? 0 : it->second.line;
}

std::vector<double> KittiCalibFile::numbers(const std::string& key, std::size_t expected) const {
  auto it = entries_.find(key);
  if (it == entries_.end()) throw Error(path_ + ": no '" + key + ":' line");
  const Entry& e = it->second;
  if (expected && e.values.size() != expected)
    throw Error(fileLineMessage(path_, e.line,
                                key + " has " + std::to_string(e.values.size()) +
                                    " values, expected " + std::to_string(expected)));
  std::vector<double> out;
  out.reserve(e.values.size());
  for (std::size_t i = 0; i < e.values.size(); ++i) {
    const std::string& t = e.values[i];
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      throw Error(fileLineMessage(path_, e.line,
                                  key + " value " + std::to_string(i + 1) + " '" + t +
                                      "' is not a finite number"));
    out.push_back(v);
  }
  return out;
}

PinholeCamera KittiCalibFile::cameraFromProjection(const std::string& key, int width,
                                                   int height) const {
  const std::vector<double> P = numbers(key, 12);
  const long ln = line(key);
  if (P[1] != 0.0 || P[4] != 0.0)
    throw Error(fileLineMessage(path_, ln, key + ": the projection matrix has skew (P[0][1] or "
                                               "P[1][0] not 0): not a rectified camera"));
  if (P[8] != 0.0 || P[9] != 0.0 || P[10] != 1.0)
    throw Error(fileLineMessage(path_, ln, key + ": the third row must be [0 0 1 *]"));
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = P[0];
  c.cx = P[2];
  c.fy = P[5];
  c.cy = P[6];
  std::string why;
  if (!c.IsValid(&why)) throw Error(fileLineMessage(path_, ln, key + ": " + why));
  return c;
}

}  // namespace monoscope::detail
