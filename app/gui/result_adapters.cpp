#include "result_adapters.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <opencv2/imgproc.hpp>

#include "monoscope/matching.h"
#include "monoscope/replay.h"

namespace monoscope::gui {

QImage frameImage(const Dataset& d, std::size_t k) {
  cv::Mat m = d.image(k);
  if (m.empty()) return {};
  if (m.channels() == 1) {
    QImage q(m.cols, m.rows, QImage::Format_Grayscale8);
    for (int y = 0; y < m.rows; ++y) std::copy_n(m.ptr<uchar>(y), m.cols, q.scanLine(y));
    return q;
  }
  cv::Mat rgb;
  cv::cvtColor(m, rgb, m.channels() == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  QImage q(rgb.cols, rgb.rows, QImage::Format_RGB888);
  for (int y = 0; y < rgb.rows; ++y) std::copy_n(rgb.ptr<uchar>(y), 3 * rgb.cols, q.scanLine(y));
  return q;
}

namespace {
// The landmark predictions from a result's estimate: where the estimator expects the log's
// landmarks (for the replay these are its own predictions: its estimate is the odometry).
std::optional<std::vector<LandmarkPrediction>> predictionsOf(const Dataset& d, const FrameResult& r) {
  if (!r.has_estimate) return std::nullopt;
  return predictLandmarks(d, r.estimate);
}

bool hasMatch(const MatchResult& mr) {
  const auto cells = static_cast<std::size_t>(mr.landmarks) * static_cast<std::size_t>(mr.features);
  return mr.cost.rows() == mr.landmarks && mr.cost.cols() == mr.features && mr.gate.size() == cells &&
         mr.landmark_to_feature.size() == static_cast<std::size_t>(mr.landmarks) &&
         mr.feature_to_landmark.size() == static_cast<std::size_t>(mr.features);
}

// match.cost as rows, +inf wherever the gate forbids the pair.
std::vector<std::vector<double>> gatedCostRows(const MatchResult& mr) {
  std::vector<std::vector<double>> rows(static_cast<std::size_t>(mr.landmarks),
                                        std::vector<double>(static_cast<std::size_t>(mr.features)));
  for (int i = 0; i < mr.landmarks; ++i)
    for (int j = 0; j < mr.features; ++j)
      rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          mr.gateAt(i, j) == GateStatus::Allowed ? mr.cost(i, j) : kForbiddenCost;
  return rows;
}

// Per feature: the forbidden landmark nearest in Mahalanobis distance (descriptor distance
// without spatial input) when every landmark is forbidden for it, else -1.
int nearestForbidden(const MatchResult& mr, int j) {
  const bool spatial = mr.mahal2.rows() == mr.landmarks && mr.mahal2.cols() == mr.features;
  const bool desc = mr.desc_dist.rows() == mr.landmarks && mr.desc_dist.cols() == mr.features;
  int best = -1;
  double bestD = 0;
  for (int i = 0; i < mr.landmarks; ++i) {
    if (mr.gateAt(i, j) == GateStatus::Allowed) return -1;
    const double dist = spatial ? mr.mahal2(i, j) : desc ? mr.desc_dist(i, j) : i;
    if (best < 0 || dist < bestD) {
      best = i;
      bestD = dist;
    }
  }
  return best;
}

// The comparison matchers, on the descriptor distances: each landmark's nearest feature among
// those whose Laplacian sign does not forbid the pair; with ratio > 0 kept only when it is
// nearer than ratio times the second nearest (Lowe's test). (feature, landmark) pairs.
std::vector<std::pair<int, int>> descriptorPairs(const MatchResult& mr, double ratio) {
  std::vector<std::pair<int, int>> pairs;
  if (mr.desc_dist.rows() != mr.landmarks || mr.desc_dist.cols() != mr.features) return pairs;
  for (int i = 0; i < mr.landmarks; ++i) {
    int best = -1;
    double second = kForbiddenCost;
    for (int j = 0; j < mr.features; ++j) {
      if (mr.gateAt(i, j) == GateStatus::SignMismatch) continue;
      const double d = mr.desc_dist(i, j);
      if (best < 0 || d < mr.desc_dist(i, best)) {
        if (best >= 0) second = mr.desc_dist(i, best);
        best = j;
      } else if (d < second) {
        second = d;
      }
    }
    if (best >= 0 && (ratio <= 0 || mr.desc_dist(i, best) < ratio * second)) pairs.emplace_back(best, i);
  }
  return pairs;
}
}  // namespace

std::optional<CameraMatch> cameraMatchOf(const FrameResult& r) { return r.association(); }

bool addMatchOverlay(const MclFrameResult& r, widgets::ImageViewModel* m, const Comparison& cmp) {
  return addMatchOverlay(CameraMatch{&r.keypoints, &r.match_input, &r.match, &r.match_landmark_ids}, m,
                         cmp);
}

bool addMatchOverlay(const CameraMatch& c, widgets::ImageViewModel* m, const Comparison& cmp) {
  struct View {
    const std::vector<cv::KeyPoint>& keypoints;
    const MatchInput& match_input;
    const std::vector<int>& match_landmark_ids;
  } r{*c.keypoints, *c.input, *c.row_ids};
  const MatchResult& mr = *c.match;
  if (r.keypoints.empty() && mr.landmarks == 0) return false;
  const bool match = hasMatch(mr) && static_cast<std::size_t>(mr.features) == r.keypoints.size();
  m->features.clear();
  for (std::size_t j = 0; j < r.keypoints.size(); ++j) {
    const cv::KeyPoint& k = r.keypoints[j];
    widgets::ImageFeature f;
    f.x = k.pt.x;
    f.y = k.pt.y;
    f.size = k.size;
    f.angle_deg = k.angle;
    const auto& signs = r.match_input.feature_sign;
    f.sign = j < signs.size() ? signs[j] : (k.class_id == 1 || k.class_id == -1 ? k.class_id : 0);
    m->features.push_back(f);
  }
  m->predictions.clear();
  m->outcome.assign(m->features.size(), widgets::FeatureOutcome::Unmatched);
  m->matched_prediction.assign(m->features.size(), -1);
  m->best_gated_prediction.assign(m->features.size(), -1);
  m->cost.clear();
  m->comparison.clear();
  if (!match) return true;
  const auto& in = r.match_input;
  for (int i = 0; i < mr.landmarks; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    widgets::ImagePrediction p;
    if (ui < in.predicted_px.size()) {
      p.x = in.predicted_px[ui].x();
      p.y = in.predicted_px[ui].y();
    }
    if (ui < in.innovation_cov_px2.size()) p.cov = in.innovation_cov_px2[ui];
    p.landmark_id = ui < r.match_landmark_ids.size() ? r.match_landmark_ids[ui] : i;
    p.matched = !mr.landmarkUnmatched(i);
    m->predictions.push_back(p);
  }
  for (int j = 0; j < mr.features; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    const int i = mr.feature_to_landmark[uj];
    if (i >= 0) {
      m->outcome[uj] = widgets::FeatureOutcome::Matched;
      m->matched_prediction[uj] = i;
    } else if (mr.landmarks > 0) {
      m->best_gated_prediction[uj] = nearestForbidden(mr, j);
      m->outcome[uj] = m->best_gated_prediction[uj] >= 0 ? widgets::FeatureOutcome::GatedOut
                                                         : widgets::FeatureOutcome::NewCandidate;
    }
  }
  m->cost = gatedCostRows(mr);
  m->comparison = descriptorPairs(mr, cmp.matcher == "ratio" ? cmp.ratio : 0.0);
  m->comparison_name = cmp.matcher == "ratio" ? "ratio" : "nn";
  return true;
}

widgets::AssignmentViewModel assignmentModel(const FrameResult& r) {
  widgets::AssignmentViewModel a;
  const auto cm = cameraMatchOf(r);
  if (!cm || !hasMatch(*cm->match)) return a;
  const MatchResult& mr = *cm->match;
  a.cost = gatedCostRows(mr);
  a.row_to_col = mr.landmark_to_feature;
  a.row_ids = *cm->row_ids;
  a.unmatched_cost = 0.5 * mr.nonmatch_cost;
  return a;
}

widgets::ImageViewModel imageModel(const Dataset& d, const FrameResult& r, const Comparison& cmp) {
  widgets::ImageViewModel m;
  m.image = frameImage(d, r.frame);
  m.caption = "frame " + std::to_string(r.frame) + "   t = " +
              std::to_string(r.time_s - d.frame(0).t).substr(0, 7) + " s";
  if (const auto cm = cameraMatchOf(r))
    if (addMatchOverlay(*cm, &m, cmp)) return m;
  if (const auto preds = predictionsOf(d, r)) {
    for (const auto& p : *preds) {
      if (!p.visible || !d.camera()) continue;
      widgets::ImagePrediction ip;
      ip.x = p.pixel.x();
      ip.y = p.pixel.y();
      ip.cov = Eigen::Matrix2d::Identity();  // dead reckoning carries no uncertainty
      ip.landmark_id = p.landmark_id;
      m.predictions.push_back(ip);
    }
  }
  return m;
}

widgets::BearingStripModel bearingModel(const Dataset& d, const FrameResult& r) {
  widgets::BearingStripModel m;
  if (d.bearingSensor()) m.fov_half_rad = d.bearingSensor()->fov_half_rad;
  const Frame& f = d.frame(r.frame);
  for (const auto& b : f.bearings) {
    m.measured.push_back(b.bearing_rad);
    m.measured_id.push_back(b.landmark_id);
  }
  if (const auto preds = predictionsOf(d, r)) {
    for (const auto& p : *preds) {
      if (!p.visible) continue;
      m.predicted.push_back(p.bearing_rad);
      m.predicted_id.push_back(p.landmark_id);
    }
  }
  for (std::size_t i = 0; i < m.measured_id.size(); ++i)
    for (std::size_t j = 0; j < m.predicted_id.size(); ++j)
      if (m.measured_id[i] >= 0 && m.measured_id[i] == m.predicted_id[j])
        m.pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  return m;
}

std::vector<double> datasetBounds(const Dataset& d) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](double x, double y) {
    x0 = std::min(x0, x); x1 = std::max(x1, x);
    y0 = std::min(y0, y); y1 = std::max(y1, y);
  };
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& f = d.frame(k);
    grow(f.odometry.x, f.odometry.y);
    if (f.ground_truth) grow(f.ground_truth->x, f.ground_truth->y);
  }
  if (d.landmarks())
    for (const auto& l : d.landmarks()->landmarks) grow(l.position.x(), l.position.y());
  if (x0 > x1) return {};
  const double pad = 0.05 * std::max(x1 - x0, y1 - y0) + 0.2;
  return {x0 - pad, x1 + pad, y0 - pad, y1 + pad};
}

widgets::DepthHistogramModel depthModel(const FrameResult& r, int candidate) {
  widgets::DepthHistogramModel m;
  const auto cands = r.landmarkCandidates();
  if (!cands) {
    m.empty_message = "No landmark candidates: this estimator initialises no landmarks.\n"
                      "SLAM does (pick slam in the toolbar's Estimator box).";
    return m;
  }
  if (cands->empty() && candidate < 0) {
    m.empty_message = "No landmark candidate at this frame:\nevery observed landmark is "
                      "already mapped, or none was seen yet.";
    return m;
  }
  const auto converted = r.convertedCandidates();
  auto isConverted = [&](int id) {
    return std::find(converted.begin(), converted.end(), id) != converted.end();
  };
  const CandidateFacet* c = nullptr;
  for (const auto& cc : *cands) {
    if (cc.id == candidate) c = &cc;
    // By default the live candidate observed most often (ties: the newest): a new one is flat.
    if (candidate < 0 && cc.alive > 0 && (!c || cc.frames >= c->frames)) c = &cc;
  }
  if (!c && candidate >= 0) {
    const bool conv = isConverted(candidate);
    m.title = "candidate " + std::to_string(candidate) +
              (conv ? ": converted into a landmark at this frame"
                    : ": no longer a candidate (converted or dropped earlier)");
    m.converted = conv;
    return m;
  }
  if (!c) c = &cands->back();
  m.title = "candidate " + std::to_string(c->id) + " (" + std::to_string(c->alive) +
            " hypotheses alive, " + std::to_string(c->frames) + " observations)";
  if (c->depth_m) m.depths_m = *c->depth_m;
  if (c->weight) m.weights = *c->weight;
  if (c->pruned)
    for (auto p : *c->pruned) m.pruned.push_back(p != 0);
  m.mean_m = c->mean_depth_m;
  m.sigma_m = c->sigma_depth_m;
  m.converted = isConverted(c->id);
  return m;
}

std::vector<std::pair<int, std::string>> candidateChoices(const FrameResult& r, int selected) {
  std::vector<std::pair<int, std::string>> out;
  const auto cands = r.landmarkCandidates();
  if (!cands) return out;
  out.emplace_back(-1, "automatic: the live candidate observed most often");
  bool found = false;
  for (const auto& c : *cands) {
    out.emplace_back(c.id, std::to_string(c.id) + ": " + std::to_string(c.frames) +
                               " observations, " + std::to_string(c.alive) + " hypotheses alive");
    found = found || c.id == selected;
  }
  if (selected >= 0 && !found) out.emplace_back(selected, std::to_string(selected) + ": no longer a candidate");
  return out;
}

widgets::ParticleHistogramModel particleModel(const Dataset& d, const FrameResult& r,
                                              const std::vector<FrameSummary>& track) {
  widgets::ParticleHistogramModel m;
  const ParticleCloudFacet cloud = r.particleCloud();
  if (cloud.poses) m.particles = *cloud.poses;
  if (cloud.weights) m.weights = *cloud.weights;
  if (m.particles.empty())
    m.empty_message = cloud.poses ? "No particles at this frame."
                                  : "No particles: this estimator keeps none (the replay is dead "
                                    "reckoning).\nPick mcl, mcl-global or slam in the toolbar's "
                                    "Estimator box.";
  for (const auto& s : track)
    for (const auto& [name, v] : s.metrics)
      if (name == "neff_ratio") {
        if (m.neff_fraction.size() < s.frame) m.neff_fraction.resize(s.frame, 0.0);
        m.neff_fraction.resize(s.frame + 1);
        m.neff_fraction[s.frame] = v;
      }
  m.current_frame = static_cast<long>(r.frame);
  if (const auto& gt = d.frame(r.frame).ground_truth) {
    m.has_truth = true;
    m.truth = *gt;
  }
  return m;
}

namespace {
// Each estimated landmark's true one: the same id when every estimated id is one of the log's
// (the estimator kept the log's ids: known association), else the nearest in x-y.
void pairWithTruth(std::vector<widgets::MapLandmark>& est, const std::vector<widgets::MapLandmark>& truth) {
  if (truth.empty()) return;
  auto byId = [&](int id) -> const widgets::MapLandmark* {
    for (const auto& t : truth)
      if (t.id == id) return &t;
    return nullptr;
  };
  bool ids = true;
  for (const auto& e : est) ids = ids && byId(e.id);
  for (auto& e : est) {
    const widgets::MapLandmark* t = ids ? byId(e.id) : nullptr;
    if (!ids) {
      double best = 1e300;
      for (const auto& c : truth) {
        const double d = (c.position - e.position).head<2>().squaredNorm();
        if (d < best) {
          best = d;
          t = &c;
        }
      }
    }
    if (!t) continue;
    e.has_truth = true;
    e.truth = t->position;
    e.truth_id = t->id;
    e.truth_by_id = ids;
  }
}
}  // namespace

widgets::MapModel mapModel(const Dataset& d, const FrameResult& r,
                           const std::vector<FrameSummary>& track) {
  widgets::MapModel m;
  m.bounds = datasetBounds(d);
  const std::size_t k = r.frame;
  widgets::MapTrajectory odo{"odometry", {}, 150, 150, 150};
  widgets::MapTrajectory gt{"ground truth", {}, 30, 160, 60};
  for (std::size_t i = 0; i <= k && i < d.size(); ++i) {
    const Frame& f = d.frame(i);
    odo.poses.push_back(f.odometry);
    if (f.ground_truth) gt.poses.push_back(*f.ground_truth);
  }
  m.trajectories.push_back(odo);
  if (!gt.poses.empty()) m.trajectories.push_back(gt);
  widgets::MapTrajectory est{"estimate", {}, 40, 80, 220};
  for (const auto& s : track)
    if (s.frame <= k && s.has_estimate) est.poses.push_back(s.estimate);
  const ParticleCloudFacet cloud = r.particleCloud();
  if (cloud.poses) m.particles = *cloud.poses;
  if (cloud.weights) m.weights = *cloud.weights;
  // The replay's estimate is the odometry itself: drawn once, as the odometry.
  if (est.poses.size() > 1 && !r.estimateIsOdometry()) m.trajectories.push_back(est);
  std::vector<int> seen;
  for (const auto& b : d.frame(k).bearings) seen.push_back(b.landmark_id);
  if (const auto preds = predictionsOf(d, r))
    for (const auto& p : *preds)
      if (p.visible && d.camera()) seen.push_back(p.landmark_id);
  for (int id : r.matchedLandmarks()) seen.push_back(id);  // camera logs: matched this frame
  auto isSeen = [&](int id) { return std::find(seen.begin(), seen.end(), id) != seen.end(); };
  if (const auto map = r.estimatedMap()) {
    // An estimated map with its covariances, the log's true map under it (when it has one),
    // and the candidates' histogram means along their rays.
    if (d.landmarks())
      for (const auto& l : d.landmarks()->landmarks) {
        widgets::MapLandmark tl;
        tl.position = l.position;
        tl.id = l.id;
        m.true_landmarks.push_back(tl);
      }
    for (const auto& l : *map) {
      widgets::MapLandmark ml;
      ml.position = l.position;
      ml.covariance = l.covariance;
      ml.id = l.id;
      ml.matched = isSeen(l.id);
      m.landmarks.push_back(ml);
    }
    pairWithTruth(m.landmarks, m.true_landmarks);
    if (const auto cands = r.landmarkCandidates())
      for (const auto& c : *cands)
        if (c.alive > 0) m.candidates.push_back(c.mean_point);
    // The whole-run estimates of the last frame: the bundle-adjusted (slam_refine) and the
    // smoothed (slam_smooth_temper) path and map.
    for (const auto& w : r.wholeRunEstimates()) {
      const bool refined = w.name == "refined";
      widgets::MapTrajectory t{w.name, w.path, 0, 150, 150};
      if (!refined) {
        t.r = 140;
        t.g = 65;
        t.b = 180;
      }
      m.trajectories.push_back(std::move(t));
      auto& into = refined ? m.refined_landmarks : m.smoothed_landmarks;
      into.insert(into.end(), w.map.begin(), w.map.end());
    }
  } else if (d.landmarks())
    for (const auto& l : d.landmarks()->landmarks) {
      widgets::MapLandmark ml;
      ml.position = l.position;
      ml.id = l.id;
      ml.covariance.diagonal() = l.position_sd.cwiseAbs2();
      ml.matched = isSeen(l.id);
      m.landmarks.push_back(ml);
    }
  m.has_estimate = r.has_estimate;
  m.estimate = r.estimate;
  return m;
}

widgets::SeriesModel correctionModel(const std::vector<FrameSummary>& track, long current) {
  widgets::SeriesModel m;
  m.x_label = "t [s]";
  m.y_label = "turn scale";
  m.panel_y_labels = {"drift [rad/m]", "objective"};
  struct Metric {
    const char* name;
    const char* label;
    int panel;
    unsigned char r, g, b;
  };
  const Metric metrics[] = {{"odo_turn_scale", "turn scale s", 0, 30, 80, 200},
                            {"odo_drift_rad_per_m", "drift d", 1, 200, 110, 20},
                            {"odo_objective", "objective", 2, 40, 150, 60}};
  const double t0 = track.empty() ? 0.0 : track.front().time_s;
  for (const auto& mt : metrics) {
    widgets::Series s{mt.label, {}, {}, mt.r, mt.g, mt.b, mt.panel};
    for (const auto& f : track)
      for (const auto& [name, v] : f.metrics)
        if (name == mt.name) {
          s.t.push_back(f.time_s - t0);
          s.v.push_back(v);
        }
    if (!s.t.empty()) m.series.push_back(std::move(s));
  }
  if (m.series.empty()) {
    m.title = "no odometry correction in this run";
    m.y_label.clear();
    m.panel_y_labels.clear();
    return m;
  }
  m.title = "odometry correction";
  for (const auto& f : track)
    if (static_cast<long>(f.frame) == current) {
      m.has_cursor = true;
      m.cursor_t = f.time_s - t0;
    }
  return m;
}

widgets::SeriesModel islandModel(const std::vector<FrameSummary>& track, long current) {
  widgets::SeriesModel m;
  m.x_label = "t [s]";
  // Distinct colours for the islands, repeated after eight.
  static const unsigned char kColours[8][3] = {{30, 80, 200},  {200, 110, 20}, {40, 150, 60},
                                               {190, 40, 40},  {130, 70, 170}, {120, 90, 60},
                                               {210, 90, 170}, {90, 90, 90}};
  const double t0 = track.empty() ? 0.0 : track.front().time_s;
  std::vector<widgets::Series> bf;  // island_bf_<k>, by k
  widgets::Series best{"best particle's island", {}, {}, 30, 30, 30, 1};
  widgets::Series margin{"leader's margin", {}, {}, 40, 150, 60, 2};
  const FrameSummary* cur = nullptr;
  for (const auto& f : track) {
    const double t = f.time_s - t0;
    if (static_cast<long>(f.frame) == current) cur = &f;
    for (const auto& [name, index, v] : f.series) {
      if (name == "best_island") {
        // Drawn as steps: the island holds until the frame it changes.
        if (!best.v.empty() && best.v.back() != v) {
          best.t.push_back(t);
          best.v.push_back(best.v.back());
        }
        best.t.push_back(t);
        best.v.push_back(v);
      } else if (name == "island_margin") {
        margin.t.push_back(t);
        margin.v.push_back(v);
      } else if (name == "island_bf" && index >= 0) {
        const auto k = static_cast<std::size_t>(index);
        while (bf.size() <= k) {
          const std::size_t i = bf.size();
          const auto* c = kColours[i % 8];
          bf.push_back({"island " + std::to_string(i), {}, {}, c[0], c[1], c[2], 0});
        }
        bf[k].t.push_back(t);
        bf[k].v.push_back(std::max(v, kIslandFloorNats));
      }
    }
  }
  if (best.t.empty()) {
    m.title = "no islands in this run (slam_islands = 1, or not a SLAM run)";
    return m;
  }
  m.y_label = "vs leader [nats]";
  m.panel_y_labels = {"best island", "margin [nats]"};
  for (auto& s : bf)
    if (!s.t.empty()) m.series.push_back(std::move(s));
  m.series.push_back(std::move(best));
  if (!margin.t.empty()) m.series.push_back(std::move(margin));
  std::ostringstream title;
  title << "islands";
  if (cur) {
    m.has_cursor = true;
    m.cursor_t = cur->time_s - t0;
    long bestIsland = -1, leader = -1;
    double lead = -1.0;
    for (const auto& [name, index, v] : cur->series) {
      if (name == "best_island") bestIsland = static_cast<long>(v);
      if (name == "island_margin") lead = v;
      if (name == "island_bf" && index >= 0 && v == 0.0 && leader < 0) leader = index;
    }
    if (bestIsland >= 0) title << ": best particle in " << bestIsland;
    if (leader >= 0) title << ", leader " << leader;
    if (lead >= 0.0) {
      title.setf(std::ios::fixed);
      title.precision(1);
      title << " by " << lead << " nats";
    }
  }
  m.title = title.str();
  return m;
}

namespace {
constexpr const char* kPositionError = "position error [m]";
constexpr const char* kHeadingError = "heading error [deg]";

std::string typedLabel(const SeriesValue& v) {
  return v.index < 0 ? v.series : v.series + "[" + std::to_string(v.index) + "]";
}
std::string timingLabel(const std::string& stage) { return "time: " + stage + " [ms]"; }

// The value of `choice` at frame s, if it has one.
std::optional<double> valueAt(const Dataset& d, const FrameSummary& s, const std::string& choice) {
  if (choice == kPositionError || choice == kHeadingError) {
    const auto& gt = d.frame(s.frame).ground_truth;
    if (!gt || !s.has_estimate) return std::nullopt;
    if (choice == kPositionError) return std::hypot(s.estimate.x - gt->x, s.estimate.y - gt->y);
    return std::fabs(rad2deg(wrapPi(s.estimate.beta - gt->beta)));
  }
  for (const auto& [n, v] : s.metrics)
    if (n == choice) return v;
  for (const auto& v : s.series)
    if (typedLabel(v) == choice) return v.value;
  for (const auto& [n, v] : s.timings_ms)
    if (timingLabel(n) == choice) return v;
  return std::nullopt;
}
}  // namespace

std::vector<std::string> seriesChoices(const Dataset& d, const std::vector<FrameSummary>& track) {
  std::vector<std::string> out;
  auto note = [&](const std::string& n) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  };
  for (const auto& s : track)
    if (s.has_estimate && d.frame(s.frame).ground_truth) {
      note(kPositionError);
      note(kHeadingError);
      break;
    }
  for (const auto& s : track) {
    for (const auto& [n, v] : s.metrics) note(n);
    for (const auto& v : s.series) note(typedLabel(v));
    for (const auto& [n, v] : s.timings_ms) note(timingLabel(n));
  }
  return out;
}

widgets::SeriesModel metricSeriesModel(const Dataset& d, const std::vector<FrameSummary>& track,
                                       const std::string& choice, long current) {
  widgets::SeriesModel m;
  m.x_label = "t [s]";
  const double t0 = track.empty() ? 0.0 : d.frame(0).t;
  widgets::Series s{choice, {}, {}, 30, 80, 200, 0};
  for (const auto& f : track)
    if (const auto v = valueAt(d, f, choice)) {
      s.t.push_back(f.time_s - t0);
      s.v.push_back(*v);
    }
  if (s.t.empty()) {
    m.title = track.empty() ? "no frames computed yet: open a log" :
              choice.empty() ? "no per-frame metric in this run" :
                               "no values of " + choice + " in the frames computed so far";
    return m;
  }
  m.title = choice;
  m.y_label = choice;
  m.series.push_back(std::move(s));
  for (const auto& f : track)
    if (static_cast<long>(f.frame) == current) {
      m.has_cursor = true;
      m.cursor_t = f.time_s - t0;
    }
  return m;
}

}  // namespace monoscope::gui
