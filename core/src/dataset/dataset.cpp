#include "monoscope/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "dataset/text_table.h"
#include "monoscope/atomic_file.h"
#include "monoscope/error.h"

namespace monoscope {

ParamModule DatasetOptions::paramModule() {
  return {"dataset", "Datasets", MONOSCOPE_PARAM_DEFS(MONOSCOPE_DATASET_PARAMS, "dataset"), {}};
}

DatasetOptions DatasetOptions::fromParams(const ParamSet& p_) {
  DatasetOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_DATASET_PARAMS)
  o_.motion = MotionOptions::fromParams(p_);
  o_.odometry_turn_scale = p_.real("sim_turn_scale");
  o_.odometry_drift_rad_per_m = p_.real("sim_drift_rad_per_m");
  o_.seed = p_.seed();
  return o_;
}

bool DatasetOptions::IsValid(std::string* why_) const {
  const DatasetOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_DATASET_PARAMS)
  if (!motion.IsValid(why_)) return false;
  if (!std::isfinite(odometry_turn_scale) || !std::isfinite(odometry_drift_rad_per_m)) {
    if (why_) *why_ = "the synthetic odometry's turn scale and drift must be finite";
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- landmark map

const Landmark* LandmarkMap::find(int id) const {
  auto it = std::lower_bound(landmarks.begin(), landmarks.end(), id,
                             [](const Landmark& l, int v) { return l.id < v; });
  return it != landmarks.end() && it->id == id ? &*it : nullptr;
}

LandmarkMap LandmarkMap::read(const std::string& path) {
  detail::TextTableOptions to;
  to.min_fields = 4;
  to.strict = true;  // a map is small: a cut line is an error, never a silent loss
  LandmarkMap m;
  bool noHeight = false, signs = false;
  // "# descriptor: TYPE" in the header names the descriptor type.
  {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] != '#') break;
      if (line.find("no-height") != std::string::npos) noHeight = true;
      if (line.rfind("# signs", 0) == 0) signs = true;
      const auto k = line.find("descriptor:");
      if (k != std::string::npos) {
        std::string v = line.substr(k + 11);
        v.erase(0, v.find_first_not_of(" \t"));
        v.erase(v.find_last_not_of(" \t\r") + 1);
        m.descriptor_type = v;
      }
    }
  }
  const auto rows = detail::readTextTable(path, to, nullptr);
  std::size_t descDim = 0;
  long descLine = 0;
  for (const auto& r : rows) {
    Landmark l;
    const long long id = detail::fieldInteger(path, r, 0, "landmark id");
    if (id < 0 || id > 2147483647)
      throw Error(fileLineMessage(path, r.line, "landmark id must be in [0, 2^31)"));
    l.id = static_cast<int>(id);
    l.position = {detail::fieldNumber(path, r, 1, "x"), detail::fieldNumber(path, r, 2, "y"),
                  detail::fieldNumber(path, r, 3, "z")};
    l.has_height = !noHeight;
    std::size_t first = 4;
    if (signs) {
      if (r.fields.size() < 5)
        throw Error(fileLineMessage(path, r.line, "the header says '# signs': expected id x y z sign"));
      const long long sg = detail::fieldInteger(path, r, 4, "sign");
      if (sg < -1 || sg > 1)
        throw Error(fileLineMessage(path, r.line, "sign must be -1, 0 or 1"));
      l.sign = static_cast<int>(sg);
      first = 5;
    }
    const std::size_t nd = r.fields.size() - first;
    if (nd > 0) {
      if (descDim == 0) {
        descDim = nd;
        descLine = r.line;
      } else if (nd != descDim) {
        throw Error(fileLineMessage(path, r.line,
                                    "descriptor has " + std::to_string(nd) + " values, line " +
                                        std::to_string(descLine) + " has " +
                                        std::to_string(descDim)));
      }
      l.descriptor.resize(nd);
      for (std::size_t i = 0; i < nd; ++i)
        l.descriptor[i] =
            static_cast<float>(detail::fieldNumber(path, r, first + i, "descriptor value"));
    }
    m.landmarks.push_back(std::move(l));
  }
  std::stable_sort(m.landmarks.begin(), m.landmarks.end(),
                   [](const Landmark& a, const Landmark& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < m.landmarks.size(); ++i)
    if (m.landmarks[i].id == m.landmarks[i - 1].id)
      throw Error(path + ": landmark id " + std::to_string(m.landmarks[i].id) + " appears twice");
  return m;
}

void LandmarkMap::write(const std::string& path) const {
  AtomicFile file(path);
  std::FILE* f = file.get();
  std::fprintf(f, "# monoscope landmark map: id x y z [descriptor values], metres, world frame "
                  "(z up)\n");
  if (!descriptor_type.empty()) std::fprintf(f, "# descriptor: %s\n", descriptor_type.c_str());
  if (!landmarks.empty() && std::none_of(landmarks.begin(), landmarks.end(),
                                         [](const Landmark& l) { return l.has_height; }))
    std::fprintf(f, "# no-height (a 2-D map: z is unused)\n");
  const bool signs =
      std::any_of(landmarks.begin(), landmarks.end(), [](const Landmark& l) { return l.sign != 0; });
  if (signs) std::fprintf(f, "# signs (the Laplacian sign -1/0/1 follows z)\n");
  for (const auto& l : landmarks) {
    std::fprintf(f, "%d %.17g %.17g %.17g", l.id, l.position.x(), l.position.y(), l.position.z());
    if (signs) std::fprintf(f, " %d", l.sign);
    for (float d : l.descriptor) std::fprintf(f, " %.9g", static_cast<double>(d));
    std::fputc('\n', f);
  }
  file.commit();
}

// ---------------------------------------------------------------- Dataset helpers

std::size_t Dataset::frameNearest(double t) const {
  const std::size_t n = size();
  if (n == 0) throw Error("frameNearest: the dataset has no frames");
  std::size_t lo = 0, hi = n;  // first frame with time >= t
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (frame(mid).t < t) lo = mid + 1;
    else hi = mid;
  }
  if (lo == n) return n - 1;
  if (lo == 0) return 0;
  return (t - frame(lo - 1).t <= frame(lo).t - t) ? lo - 1 : lo;
}

std::vector<TimedPose> Dataset::odometryTrack() const {
  std::vector<TimedPose> v;
  v.reserve(size());
  for (std::size_t k = 0; k < size(); ++k) v.push_back({frame(k).t, frame(k).odometry});
  return v;
}

std::vector<TimedPose> Dataset::groundTruthAtFrames() const {
  std::vector<TimedPose> v;
  for (std::size_t k = 0; k < size(); ++k)
    if (frame(k).ground_truth) v.push_back({frame(k).t, *frame(k).ground_truth});
  return v;
}

// ---------------------------------------------------------------- MemoryDataset

void MemoryDataset::finalize() {
  for (std::size_t k = 0; k < frames.size(); ++k) {
    Frame& f = frames[k];
    f.index = k;
    if (!std::isfinite(f.t))
      throw Error(info_.name + ": frame " + std::to_string(k) + " has a non-finite time");
    if (k > 0 && f.t < frames[k - 1].t)
      throw Error(info_.name + ": frame " + std::to_string(k) + " time goes backwards");
    std::stable_sort(f.bearings.begin(), f.bearings.end(),
                     [](const BearingObservation& a, const BearingObservation& b) {
                       return a.t < b.t;
                     });
  }
  if (landmark_map)
    std::stable_sort(landmark_map->landmarks.begin(), landmark_map->landmarks.end(),
                     [](const Landmark& a, const Landmark& b) { return a.id < b.id; });
  info_.has_images = std::any_of(frames.begin(), frames.end(),
                                 [](const Frame& f) { return f.hasImage(); });
  info_.has_bearings = std::any_of(frames.begin(), frames.end(),
                                   [](const Frame& f) { return !f.bearings.empty(); });
  info_.has_ground_truth =
      !ground_truth_track.empty() ||
      std::any_of(frames.begin(), frames.end(),
                  [](const Frame& f) { return f.ground_truth.has_value(); });
}

const Frame& MemoryDataset::frame(std::size_t k) const {
  if (k >= frames.size())
    throw Error(info_.name + ": frame " + std::to_string(k) + " out of range (the log has " +
                std::to_string(frames.size()) + " frames)");
  return frames[k];
}

cv::Mat MemoryDataset::image(std::size_t k) const {
  const Frame& f = frame(k);
  if (f.image_path.empty()) return {};
  {
    std::lock_guard<std::mutex> lock(cacheMutex_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it)
      if (it->k == k) {
        CacheEntry e = *it;
        cache_.erase(it);
        cache_.push_back(e);
        return e.img;
      }
  }
  if (!detail::fileExists(f.image_path))
    throw Error(f.image_path + ": cannot read image of frame " + std::to_string(k) +
                " (no such file)");
  cv::Mat img;
  try {
    img = cv::imread(f.image_path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(f.image_path + ": cannot read image of frame " + std::to_string(k) + " (" +
                e.msg + ")");
  }
  if (img.empty())
    throw Error(f.image_path + ": cannot read image of frame " + std::to_string(k) +
                " (not a readable image)");
  if (img.depth() != CV_8U) {
    cv::Mat c;
    double scale = img.depth() == CV_16U ? 1.0 / 256.0 : 1.0;
    img.convertTo(c, CV_8U, scale);
    img = c;
  }
  if (img.channels() == 4) {
    std::vector<cv::Mat> ch;  // drop alpha
    cv::split(img, ch);
    ch.pop_back();
    cv::merge(ch, img);
  }
  std::lock_guard<std::mutex> lock(cacheMutex_);
  cache_.push_back({k, img});
  while (cache_.size() > 8) cache_.erase(cache_.begin());
  return img;
}

}  // namespace monoscope
