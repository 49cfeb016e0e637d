// SlamFrameResult's facets (session.h): what the views draw of a SLAM frame.
#include <cmath>
#include <limits>

#include "monoscope/slam.h"
#include "monoscope/slam_refine.h"

namespace monoscope {

ParticleCloudFacet SlamFrameResult::particleCloud() const { return {&particles, &weights}; }

std::optional<AssociationFacet> SlamFrameResult::association() const {
  if (keypoints.empty()) return std::nullopt;  // bearing-only logs
  return AssociationFacet{&keypoints, &match.input, &match.match, &match.row_ids};
}

std::optional<std::vector<MapPointEstimate>> SlamFrameResult::estimatedMap() const {
  std::vector<MapPointEstimate> out;
  out.reserve(map.size());
  for (const auto& l : map) out.push_back({l.id, l.mean, l.cov});
  return out;
}

std::vector<int> SlamFrameResult::matchedLandmarks() const {
  std::vector<int> ids;
  for (const auto& q : pairs)
    if (q.kind == SlamPair::Landmark) ids.push_back(q.landmark_id);
  return ids;
}

std::optional<std::vector<CandidateFacet>> SlamFrameResult::landmarkCandidates() const {
  std::vector<CandidateFacet> out;
  out.reserve(candidates.size());
  for (const auto& c : candidates) {
    CandidateFacet f;
    f.id = c.id;
    f.frames = c.frames;
    f.alive = c.alive;
    f.depth_m = &c.depth_m;
    f.weight = &c.weight;
    f.pruned = &c.pruned;
    f.mean_depth_m = c.mean_depth_m;
    f.sigma_depth_m = c.sigma_depth_m;
    f.mean_point = c.point(c.mean_depth_m);
    out.push_back(f);
  }
  return out;
}

std::vector<TrajectoryFacet> SlamFrameResult::wholeRunEstimates() const {
  std::vector<TrajectoryFacet> out;
  auto add = [&](const char* name, const std::vector<TimedPose>& path,
                 const std::vector<SlamLandmark>& lm) {
    TrajectoryFacet t;
    t.name = name;
    for (const auto& q : path) t.path.push_back(q.pose);
    for (const auto& l : lm) t.map.push_back(l.mean);
    out.push_back(std::move(t));
  };
  if (refined) add("refined", refined->path, refined->map);
  if (smoothed) add("smoothed", smoothed->path, smoothed->map);
  return out;
}

std::vector<SeriesValue> SlamFrameResult::series() const {
  std::vector<SeriesValue> out;
  const auto& ev = island_log_evidence;
  if (ev.size() <= 1) return out;
  out.push_back({"best_island", -1, static_cast<double>(best_island)});
  double lead = -std::numeric_limits<double>::infinity(), second = lead;
  for (double e : ev) {
    if (e > lead) {
      second = lead;
      lead = e;
    } else if (e > second) {
      second = e;
    }
  }
  if (!std::isfinite(lead)) return out;
  if (std::isfinite(second)) out.push_back({"island_margin", -1, lead - second});
  if (ev.size() > kSlamIslandMetricsMax) return out;
  for (std::size_t k = 0; k < ev.size(); ++k)
    if (std::isfinite(ev[k])) out.push_back({"island_bf", static_cast<int>(k), ev[k] - lead});
  return out;
}

}  // namespace monoscope
