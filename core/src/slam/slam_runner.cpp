// Drives a SlamFilter over a Dataset: the odometry feed, the frames' observations, the
// per-frame result and the end-of-run work (slam_runner.h).
#include "monoscope/slam_runner.h"
#include "monoscope/slam_refine.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "monoscope/error.h"

namespace monoscope {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

// ---------------------------------------------------------------- runner

namespace {
struct SlamFilterState final : FilterState {
  SlamState s;
  SlamCursor cursor;
  std::size_t bytes() const override {
    std::size_t b = sizeof(SlamState) + s.poses.size() * (sizeof(Pose2) + 8 + 2 * 16);
    for (const auto& c : s.candidates) b += c.depth_m.size() * 17 + sizeof(c);
    for (const auto& pc : s.particle_candidates) b += pc.size() * 16;
    return b;
  }
};
}  // namespace

namespace {
// The commit rule weighs the window's turns against the odometry noise the filter assumes.
void setCorrectorNoise(OdometryCorrector& c, const ParamSet& p) {
  const auto [perRad, perM] = odometryHeadingNoise(MotionOptions::fromParams(p));
  c.setHeadingNoise(perRad, perM);
}

OdometryFeedOptions feedOptions(const SlamOptions& o) {
  return {o.slam_odom_delay_s, o.slam_step_max_s, o.slam_odom_scale_for, o.slam_odom_scale_rot};
}

std::shared_ptr<const FeatureExtractor> slamExtractor(const ParamSet& p, const SlamOptions& o) {
  ParamSet q = p;
  const int cap = o.slam_camera_features, surfCap = q.integer("surf_max_keypoints");
  if (cap > 0 && (surfCap == 0 || surfCap > cap))
    q.setOrThrow("surf_max_keypoints", static_cast<double>(cap));
  return makeFeatureExtractor("usurf", q);
}

// The islands' metrics of a frame as named metrics: SlamFrameResult::series(), a family member
// named "<series>_<index>" (SlamFrameResult::island_log_evidence documents them).
void appendIslandMetrics(const SlamFrameResult& r,
                         std::vector<std::pair<std::string, double>>* metrics) {
  for (const SeriesValue& v : r.series())
    metrics->push_back(
        {v.index < 0 ? v.series : v.series + "_" + std::to_string(v.index), v.value});
}
}  // namespace

SlamRunner::SlamRunner(const Dataset& d, const ParamSet& p)
    : data_(d), o_(SlamOptions::fromParams(p)),
      filter_(o_, MotionOptions::fromParams(p), p.seed()),
      feed_(d, feedOptions(o_), "slam_step_max_s"),
      corrector_(OdometryCorrectionOptions::fromParams(p), odometryCorrectorSensor(d)),
      match_(MatchOptions::fromParams(p)), params_(p) {
  setCorrectorNoise(corrector_, p);
  if (d.empty()) throw Error(d.name() + ": the log has no frames");
  if (d.bearingSensor()) {
    sensor_ = *d.bearingSensor();
  } else {
    if (!d.camera() || !d.info().has_images)
      throw Error(d.name() +
                  ": SLAM needs bearing observations or a camera with images; this log has "
                  "neither");
    extractor_ = slamExtractor(p, o_);
    camera_ = *d.camera();
    mount_ = d.mount();
    sensor_ = odometryCorrectorSensor(d);
  }
}

void SlamRunner::reset(const ParamSet& p) {
  params_ = p;
  o_ = SlamOptions::fromParams(p);
  filter_ = SlamFilter(o_, MotionOptions::fromParams(p), p.seed());
  cursor_ = SlamCursor();
  feed_.setOptions(feedOptions(o_));
  corrector_ = OdometryCorrector(OdometryCorrectionOptions::fromParams(p), sensor_);
  setCorrectorNoise(corrector_, p);
  match_ = MatchOptions::fromParams(p);
  if (cameraMode()) extractor_ = slamExtractor(p, o_);
}

void SlamRunner::setParams(const ParamSet& p) {
  params_ = p;
  o_ = SlamOptions::fromParams(p);
  filter_.setOptions(o_, MotionOptions::fromParams(p));
  feed_.setOptions(feedOptions(o_));
  corrector_ = OdometryCorrector(OdometryCorrectionOptions::fromParams(p), sensor_);
  setCorrectorNoise(corrector_, p);
  match_ = MatchOptions::fromParams(p);
  if (cameraMode()) extractor_ = slamExtractor(p, o_);
}

std::shared_ptr<const FilterState> SlamRunner::snapshot() const {
  auto s = std::make_shared<SlamFilterState>();
  s->s = filter_.state();
  s->cursor = cursor_;
  return s;
}

void SlamRunner::restore(const FilterState& st) {
  const auto* s = dynamic_cast<const SlamFilterState*>(&st);
  if (!s) throw Error("slam: restore() given a state that is not a SLAM state");
  filter_.state() = s->s;
  cursor_ = s->cursor;
}

std::shared_ptr<const FrameResult> SlamRunner::step(std::size_t k) {
  if (k != cursor_.next_frame)
    throw Error("slam: step(" + std::to_string(k) + ") but the next frame is " +
                std::to_string(cursor_.next_frame));
  return std::make_shared<const SlamFrameResult>(stepNext());
}

void SlamRunner::observeImage(std::size_t k, SlamFrameResult& res) {
  const Frame& f = data_.frame(k);
  auto t0 = Clock::now();
  propagateTo(f.t);
  res.timing.predict_ms += msSince(t0);
  if (!f.hasImage()) return;
  const cv::Mat img = data_.image(k);
  t0 = Clock::now();
  FeatureSet fs = extractor_->extract(img);
  res.timing.extract_ms = msSince(t0);
  res.observations = static_cast<int>(fs.keypoints.size());
  SlamFeatures z;
  z.descriptors = fs.descriptors;
  for (const cv::KeyPoint& kp : fs.keypoints) {
    z.uv.emplace_back(kp.pt.x, kp.pt.y);
    z.signs.push_back(kp.class_id);
    z.response.push_back(kp.response);
  }
  t0 = Clock::now();
  res.pairs = filter_.observeFeatures(z, camera_, mount_, match_, &res.converged_ids, &res.match);
  res.timing.update_ms += msSince(t0);
  if (corrector_.enabled()) {
    std::vector<OdometrySighting> seen;
    for (const SlamPair& pr : res.pairs)
      if (pr.kind != SlamPair::NewCandidate)
        seen.push_back({pr.landmark_id, pixelBearing(camera_, mount_, pr.measured_px)});
    corrector_.add(cursor_.odo, f.t, odometryAt(f.t), seen);
  }
  res.keypoints = std::move(fs.keypoints);
}

void SlamRunner::propagateTo(double t) {
  feed_.propagate(&cursor_.feed, t, corrector_.enabled() ? &cursor_.odo.applied : nullptr,
                  [this](const Pose2& prev, const Pose2& target, double dt_s) {
                    filter_.predict(prev, target, dt_s);
                  });
}

std::vector<SlamLandmark> SlamRunner::mapOf(std::size_t i) const {
  const SlamState& s = filter_.state();
  std::vector<SlamLandmark> map;
  s.maps.at(i).forEach([&](const SlamLandmark& l) {
    if (!deletedLandmark(l.id)) map.push_back(l);
  });
  return map;
}

bool SlamRunner::deletedLandmark(int id) const {
  // Camera logs: a deleted landmark (no appearance any more) is not part of the map.
  const auto& app = filter_.state().appearance;
  return cameraMode() && (static_cast<std::size_t>(id) >= app.size() || !app[static_cast<std::size_t>(id)]);
}

void SlamRunner::observeBearings(const Frame& f, SlamFrameResult& res) {
  // Observations in groups of equal time, each processed at its own time.
  const auto& obs = f.bearings;
  forEachBearingGroup(obs, [this](double t) { propagateTo(t); }, &res.timing.predict_ms,
                      [&](std::size_t g, std::size_t h) {
    const auto t0 = Clock::now();
    std::vector<std::pair<double, int>> z;
    for (std::size_t j = g; j < h; ++j) z.emplace_back(obs[j].bearing_rad, obs[j].landmark_id);
    auto pairs = filter_.observe(z, sensor_, &res.converged_ids);
    if (corrector_.enabled()) {
      std::vector<OdometrySighting> seen;
      for (const auto& [bearing, id] : z) seen.push_back({id, bearing});
      corrector_.add(cursor_.odo, obs[g].t, odometryAt(obs[g].t), seen);
    }
    for (auto& p : pairs) {
      p.observation += static_cast<int>(g);
      res.pairs.push_back(p);
    }
    res.timing.update_ms += msSince(t0);
  });
}

std::shared_ptr<const SlamSmoothed> SlamRunner::smoothedEstimate() const {
  auto sm = std::make_shared<SlamSmoothed>(filter_.smoothed(o_.slam_smooth_temper));
  sm->map.erase(std::remove_if(sm->map.begin(), sm->map.end(),
                               [&](const SlamLandmark& l) { return deletedLandmark(l.id); }),
                sm->map.end());
  return sm;
}

double SlamRunner::refineRun(SlamFrameResult& res) {
  const auto t0 = Clock::now();
  std::vector<SlamObservation> all;
  for (const auto& v : filter_.state().pixel_log) all.insert(all.end(), v->begin(), v->end());
  SlamRunSummary run;
  run.best_path = slamPathPoses(res.best_path);
  run.map = res.map;
  res.refined = std::make_shared<const SlamRefineSummary>(refineSlamRun(data_, params_, run, all, refineProgress_));
  return msSince(t0);
}

SlamFrameResult SlamRunner::stepNext() {
  if (done()) throw Error("slam: no frame left to process");
  const auto tStart = Clock::now();
  SlamState& s = filter_.state();
  const std::size_t k = cursor_.next_frame;
  const Frame& f = data_.frame(k);
  SlamFrameResult res;
  res.frame = k;
  res.time_s = f.t;
  res.ground_truth = f.ground_truth;
  if (!cursor_.initialized) {
    filter_.init(f.ground_truth ? *f.ground_truth : f.odometry, f.t);
    feed_.start(&cursor_.feed, f.t);
    cursor_.initialized = true;
    cursor_.odo = corrector_.initialState();
  }
  res.observations = static_cast<int>(f.bearings.size());
  if (cameraMode())
    observeImage(k, res);
  else
    observeBearings(f, res);
  auto t0 = Clock::now();
  propagateTo(f.t);
  if (corrector_.enabled()) corrector_.endFrame(cursor_.odo, f.t, odometryAt(f.t));
  res.odometry_correction = OdometryCorrector::result(cursor_.odo, corrector_.enabled());
  res.timing.predict_ms += msSince(t0);
  filter_.recordPaths(f.t);

  res.particles = s.poses;
  res.weights = filter_.normalizedWeights();
  res.n_eff = filter_.nEff();
  res.n_eff_ratio = s.poses.empty() ? 0.0 : res.n_eff / static_cast<double>(s.poses.size());
  res.best = filter_.bestParticle();
  res.best_pose = s.poses[res.best];
  res.best_path = s.paths[res.best];
  res.mean = filter_.estimate();
  res.has_estimate = true;
  res.estimate = res.mean.mean;
  res.map = mapOf(res.best);
  res.landmark_count = res.map.size();
  res.candidates = filter_.candidatesOf(res.best);
  res.candidate_count = res.candidates.size();
  const bool last = k + 1 >= data_.size();
  // The smoothed estimate, from the weights before any resampling.
  if (last) res.smoothed = smoothedEstimate();

  t0 = Clock::now();
  res.resampled = filter_.maybeResample();
  res.log_evidence = s.log_evidence;
  res.best_island = filter_.islandOf(res.best);
  res.island_log_evidence = filter_.islandLogEvidence();
  res.timing.resample_ms = msSince(t0);
  ++s.steps;
  cursor_.next_frame = k + 1;
  double refineMs = 0.0;
  if (cameraMode()) {
    auto px = std::make_shared<std::vector<SlamObservation>>();
    appendSlamObservations(res, px.get());
    s.pixel_log.push_back(std::move(px));
    if (last && o_.slam_refine) refineMs = refineRun(res);
  }
  res.timing.total_ms = msSince(tStart);
  res.timings_ms = {{"predict", res.timing.predict_ms},
                    {"update", res.timing.update_ms},
                    {"resample", res.timing.resample_ms}};
  if (cameraMode()) res.timings_ms.push_back({"extract", res.timing.extract_ms});
  if (res.refined) res.timings_ms.push_back({"refine", refineMs});
  res.metrics = {{"neff_ratio", res.n_eff_ratio},
                 {"landmarks", static_cast<double>(res.landmark_count)},
                 {"candidates", static_cast<double>(res.candidate_count)},
                 {"log_evidence", res.log_evidence}};
  appendIslandMetrics(res, &res.metrics);
  appendOdometryMetrics(res.odometry_correction, &res.metrics);
  return res;
}

SlamRunSummary runSlam(SlamRunner& r,
                       const std::function<RunControl(const SlamFrameResult&)>& each) {
  SlamRunSummary out;
  SlamPath best;
  while (!r.done()) {
    SlamFrameResult f = r.stepNext();
    out.mean_track.push_back({f.time_s, f.estimate});
    best = f.best_path;
    if (r.done()) {
      out.map = f.map;
      out.refined = f.refined;
      out.smoothed = f.smoothed;
    }
    ++out.frames;
    if (each && each(f) == RunControl::Stop && !r.done()) {
      out.stopped = true;
      out.map = f.map;
      break;
    }
  }
  out.best_path = slamPathPoses(best);
  return out;
}

}  // namespace monoscope
