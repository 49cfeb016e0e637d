// MCL: driving the filter over a dataset, data association, evaluation helpers.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "monoscope/assignment.h"
#include "monoscope/error.h"
#include "monoscope/localization.h"

namespace monoscope {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Pose2 lerpPose(const Pose2& a, const Pose2& b, double u) {
  return {a.x + u * (b.x - a.x), a.y + u * (b.y - a.y),
          wrapTwoPi(a.beta + u * wrapPi(b.beta - a.beta))};
}

// Ground truth at time t from a track (linear, headings along the short arc); none when t is
// outside it or in a gap longer than 0.5 s.
std::optional<Pose2> trackAt(const std::vector<TimedPose>& tr, double t) {
  if (tr.empty() || t < tr.front().t || t > tr.back().t) return std::nullopt;
  const auto it = std::lower_bound(tr.begin(), tr.end(), t,
                                   [](const TimedPose& p, double v) { return p.t < v; });
  if (it == tr.begin()) return it->pose;
  const TimedPose& b = *it;
  const TimedPose& a = *(it - 1);
  if (b.t - a.t > 0.5) return std::nullopt;
  const double u = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  return lerpPose(a.pose, b.pose, u);
}

}  // namespace

std::vector<MclPixel> associateFeatures(const MclFilter& f, const MclFeatures& z,
                                        const LandmarkMap& map, const PinholeCamera& cam,
                                        const CameraMount& mount, const MatchOptions& mo,
                                        std::vector<MclPair>* pairs, MclMatchDetail* detail) {
  if (pairs) pairs->clear();
  if (detail) *detail = MclMatchDetail();
  std::vector<MclPixel> out;
  if (z.uv.empty() || map.empty()) return out;
  if (z.descriptors.rows != static_cast<int>(z.uv.size()))
    throw Error("associateFeatures: " + std::to_string(z.uv.size()) + " feature positions but " +
                std::to_string(z.descriptors.rows) + " descriptor rows");
  const MclEstimate est = f.estimate();
  const double sig2 = f.options().mcl_pixel_sigma * f.options().mcl_pixel_sigma;
  std::vector<int> cand;
  MatchInput in;
  const double mu = 0.1 * cam.width, mv = 0.1 * cam.height;
  for (std::size_t i = 0; i < map.landmarks.size(); ++i) {
    const Landmark& l = map.landmarks[i];
    if (l.descriptor.empty() ||
        static_cast<int>(l.descriptor.size()) != z.descriptors.cols)
      continue;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    if (!projectWorldPoint(cam, mount, est.mean, l.position, &uv, &J)) continue;
    if (uv.x() < -mu || uv.y() < -mv || uv.x() > cam.width + mu || uv.y() > cam.height + mv)
      continue;
    cand.push_back(static_cast<int>(i));
    in.predicted_px.push_back(uv);
    in.innovation_cov_px2.push_back(J * est.cov * J.transpose() +
                                    sig2 * Eigen::Matrix2d::Identity());
  }
  if (cand.empty()) return out;
  in.landmark_desc = cv::Mat(static_cast<int>(cand.size()), z.descriptors.cols, CV_32F);
  for (std::size_t r = 0; r < cand.size(); ++r) {
    const auto& d = map.landmarks[static_cast<std::size_t>(cand[r])].descriptor;
    for (int c = 0; c < z.descriptors.cols; ++c)
      in.landmark_desc.at<float>(static_cast<int>(r), c) = d[static_cast<std::size_t>(c)];
  }
  z.descriptors.convertTo(in.feature_desc, CV_32F);
  in.feature_px = z.uv;
  if (!z.signs.empty()) {
    in.feature_sign = z.signs;
    for (int i : cand) in.landmark_sign.push_back(map.landmarks[static_cast<std::size_t>(i)].sign);
  }
  MatchResult r = matchFeatures(in, mo);
  for (int j = 0; j < r.features; ++j) {
    const int li = r.feature_to_landmark[static_cast<std::size_t>(j)];
    if (li < 0) continue;
    const Landmark& l = map.landmarks[static_cast<std::size_t>(cand[static_cast<std::size_t>(li)])];
    out.push_back({z.uv[static_cast<std::size_t>(j)], l.position});
    if (pairs) {
      MclPair p;
      p.observation = j;
      p.landmark_id = l.id;
      p.measured = z.uv[static_cast<std::size_t>(j)].x();
      p.predicted = in.predicted_px[static_cast<std::size_t>(li)].x();
      for (const auto& m : r.matches)
        if (m.landmark == li && m.feature == j) p.cost = m.cost;
      pairs->push_back(p);
    }
  }
  if (detail) {
    detail->match = std::move(r);
    for (int i : cand) detail->landmark_ids.push_back(map.landmarks[static_cast<std::size_t>(i)].id);
    in.landmark_desc = cv::Mat();
    in.feature_desc = cv::Mat();
    detail->input = std::move(in);
  }
  return out;
}

MclLocalizer::MclLocalizer(const Dataset& d, const ParamSet& p, bool global)
    : data_(d),
      o_(MclOptions::fromParams(p)),
      match_(MatchOptions::fromParams(p)),
      filter_(o_, MotionOptions::fromParams(p), p.seed()),
      modes_(MclModes::from(o_)),
      global_(global),
      feed_(d, {o_.mcl_odom_delay_s, o_.mcl_step_max_s, o_.mcl_odom_scale_for, o_.mcl_odom_scale_rot},
            "mcl_step_max_s"),
      corrector_(OdometryCorrectionOptions::fromParams(p), odometryCorrectorSensor(d),
                 d.landmarks() ? &*d.landmarks() : nullptr, o_.mcl_odom_scale_for) {
  if (d.empty()) throw Error("localize: the dataset '" + d.name() + "' has no frames");
  {  // the commit rule weighs the window's turns against the odometry noise the filter assumes
    const auto [perRad, perM] = odometryHeadingNoise(MotionOptions::fromParams(p));
    corrector_.setHeadingNoise(perRad, perM);
  }
  if (!d.landmarks() || d.landmarks()->empty())
    throw Error("localize: the dataset '" + d.name() + "' has no landmark map");
  map_ = *d.landmarks();
  if (d.bearingSensor()) {
    sensor_ = *d.bearingSensor();
  } else {
    // Camera mode: the extractor the map's descriptors come from.
    const std::string& type = map_.descriptor_type;
    const bool hasDesc = std::any_of(map_.landmarks.begin(), map_.landmarks.end(),
                                     [](const Landmark& l) { return !l.descriptor.empty(); });
    if (!d.camera() || !d.info().has_images || !hasDesc)
      throw Error("localize: the dataset '" + d.name() +
                  "' has no bearing observations, and no camera with images and a landmark map "
                  "with descriptors (camera mode)");
    const bool upright = type.rfind("usurf", 0) == 0;
    if (!upright && type.rfind("surf", 0) != 0)
      throw Error("localize: the dataset '" + d.name() + "': landmark descriptor type '" + type +
                  "' is not one the camera mode extracts (usurf64, usurf128, surf64, surf128)");
    ParamSet q = p;
    const bool extended = type.size() >= 3 && type.compare(type.size() - 3, 3, "128") == 0;
    q.setOrThrow("surf_extended", extended ? "true" : "false");
    const int cap = o_.mcl_camera_features, surfCap = q.integer("surf_max_keypoints");
    if (cap > 0 && (surfCap == 0 || surfCap > cap))
      q.setOrThrow("surf_max_keypoints", static_cast<double>(cap));
    extractor_ = makeFeatureExtractor(upright ? "usurf" : "surf", q);
    camera_ = *d.camera();
    mount_ = d.mount();
  }
  bounds_ = mapBounds(map_, o_.mcl_global_margin_m);
}

void MclLocalizer::propagateTo(double t) {
  MclState& s = filter_.state();
  OdometryCursor c{s.t, s.odom};
  feed_.propagate(&c, t, corrector_.enabled() ? &s.odo.applied : nullptr,
                  [this](const Pose2& prev, const Pose2& target, double dt_s) {
                    filter_.predict(prev, target, dt_s);
                  });
  s.t = c.t;
  s.odom = c.odom;
}

void MclLocalizer::observeBearings(const Frame& f, MclFrameResult& res,
                                   std::vector<MclBearing>& injectFrom) {
  // Observations in groups of equal time, each processed at its own time.
  MclState& s = filter_.state();
  const auto& obs = f.bearings;
  res.observations = static_cast<int>(obs.size());
  forEachBearingGroup(obs, [this](double t) { propagateTo(t); }, &res.timing.predict_ms,
                      [&](std::size_t g, std::size_t h) {
    auto t0 = Clock::now();
    std::vector<MclBearing> z;
    std::vector<MclPair> pairs;
    if (modes_.association == MclModes::Association::Ids) {
      for (std::size_t j = g; j < h; ++j) {
        if (obs[j].landmark_id < 0) continue;
        const Landmark* l = map_.find(obs[j].landmark_id);
        if (!l) continue;
        z.push_back({obs[j].bearing_rad, l->position.head<2>()});
        MclPair p;
        p.observation = static_cast<int>(j);
        p.landmark_id = l->id;
        p.true_landmark_id = obs[j].landmark_id;
        p.measured = obs[j].bearing_rad;
        pairs.push_back(p);
      }
    } else {
      // Ids dropped: Hungarian on the expected bearing likelihood over the particle cloud,
      // in chi-square units: c = -2 log(E_x[N(z - b(x, l); 0, sigma^2)] sqrt(2 pi) sigma),
      // which is e^2 / sigma^2 for a single particle and accounts for a spread or
      // multi-modal cloud. Pairs beyond the gate are forbidden.
      const std::vector<double> w = filter_.normalizedWeights();
      const std::size_t L = map_.landmarks.size(), M = h - g;
      CostMatrix C(static_cast<Eigen::Index>(L), static_cast<Eigen::Index>(M));
      C.setConstant(kForbiddenCost);
      const double sig = o_.mcl_bearing_sigma;
      const std::size_t n = s.particles.size();
      const std::size_t stride = std::max<std::size_t>(1, n / 500);
      std::vector<double> lik(M);
      for (std::size_t i = 0; i < L; ++i) {
        const Eigen::Vector2d lp = map_.landmarks[i].position.head<2>();
        std::fill(lik.begin(), lik.end(), 0.0);
        double sw = 0.0;
        for (std::size_t q = 0; q < n; q += stride) {
          const double b = sensor_.bearing(s.particles[q], lp);
          sw += w[q];
          for (std::size_t j = 0; j < M; ++j) {
            const double e = wrapPi(obs[g + j].bearing_rad - b) / sig;
            lik[j] += w[q] * std::exp(-0.5 * e * e);
          }
        }
        for (std::size_t j = 0; j < M; ++j) {
          const double v = sw > 0 ? lik[j] / sw : 0.0;
          if (!(v > 0)) continue;
          const double c = -2.0 * std::log(v);
          if (c <= o_.mcl_assoc_gate_chi2)
            C(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = c;
        }
      }
      AssignmentOptions ao;
      ao.row_unmatched_cost = 0.0;
      ao.col_unmatched_cost = o_.mcl_assoc_gate_chi2;
      const AssignmentResult ar = solveAssignment(C, ao);
      for (std::size_t j = 0; j < M; ++j) {
        const int i = ar.col_to_row[j];
        if (i < 0) continue;
        const Landmark& l = map_.landmarks[static_cast<std::size_t>(i)];
        z.push_back({obs[g + j].bearing_rad, l.position.head<2>()});
        MclPair p;
        p.observation = static_cast<int>(g + j);
        p.landmark_id = l.id;
        p.true_landmark_id = obs[g + j].landmark_id;
        p.measured = obs[g + j].bearing_rad;
        p.cost = C(i, static_cast<Eigen::Index>(j));
        pairs.push_back(p);
      }
    }
    res.timing.associate_ms += msSince(t0);

    t0 = Clock::now();
    const std::vector<double> lik = filter_.updateBearings(z, sensor_);
    res.timing.update_ms += msSince(t0);
    for (std::size_t q = 0; q < pairs.size(); ++q) {
      pairs[q].likelihood = lik[q];
      res.pairs.push_back(pairs[q]);
    }
    for (const auto& b : z) injectFrom.push_back(b);
    if (corrector_.enabled()) {
      std::vector<OdometrySighting> seen;
      for (const auto& q : pairs) seen.push_back({q.landmark_id, q.measured});
      corrector_.add(s.odo, obs[g].t, odometryAt(obs[g].t), seen);
    }
    if (!z.empty()) res.updated = true;
  });
}

void MclLocalizer::observeImage(std::size_t k, MclFrameResult& res) {
  auto t0 = Clock::now();
  propagateTo(data_.frame(k).t);
  res.timing.predict_ms += msSince(t0);
  if (!data_.frame(k).hasImage()) return;
  const cv::Mat img = data_.image(k);
  t0 = Clock::now();
  FeatureSet fs = extractor_->extract(img);
  res.timing.extract_ms = msSince(t0);
  res.observations = static_cast<int>(fs.keypoints.size());
  t0 = Clock::now();
  MclFeatures z;
  z.descriptors = fs.descriptors;
  for (const cv::KeyPoint& kp : fs.keypoints) {
    z.uv.emplace_back(kp.pt.x, kp.pt.y);
    z.signs.push_back(kp.class_id);
  }
  MclMatchDetail detail;
  std::vector<MclPair> pairs;
  const std::vector<MclPixel> px =
      associateFeatures(filter_, z, map_, camera_, mount_, match_, &pairs, &detail);
  res.timing.associate_ms += msSince(t0);
  t0 = Clock::now();
  const std::vector<double> lik = filter_.updatePixels(px, camera_, mount_);
  res.timing.update_ms += msSince(t0);
  for (std::size_t q = 0; q < pairs.size(); ++q) pairs[q].likelihood = lik[q];
  if (corrector_.enabled()) {
    // The matched features as bearings of their map landmarks (the pairs and px run in step).
    std::vector<OdometrySighting> seen;
    for (std::size_t q = 0; q < pairs.size() && q < px.size(); ++q)
      seen.push_back({pairs[q].landmark_id, pixelBearing(camera_, mount_, px[q].uv)});
    corrector_.add(filter_.state().odo, data_.frame(k).t, odometryAt(data_.frame(k).t), seen);
  }
  res.pairs = std::move(pairs);
  res.updated = !px.empty();
  res.keypoints = std::move(fs.keypoints);
  res.match_input = std::move(detail.input);
  res.match = std::move(detail.match);
  res.match_landmark_ids = std::move(detail.landmark_ids);
}

MclFrameResult MclLocalizer::step() {
  if (done()) throw Error("localize: no frame left to process");
  const auto tStart = Clock::now();
  MclState& s = filter_.state();
  const std::size_t k = s.next_frame;
  const Frame& f = data_.frame(k);
  MclFrameResult res;
  res.frame = k;
  if (!s.initialized) {
    const MclState keep = s;  // the rng state and bookkeeping survive init
    if (global_) {
      filter_.initGlobal(bounds_);
    } else {
      const Pose2 start = f.ground_truth ? *f.ground_truth : f.odometry;
      filter_.initTracking(start);
    }
    s.t = f.t;
    s.odom = odometryAt(f.t);
    s.initialized = true;
    s.next_frame = keep.next_frame;
    s.odo = corrector_.initialState();
  }

  std::vector<MclBearing> injectFrom;  // matched observations, for sensor resetting
  if (cameraMode())
    observeImage(k, res);
  else
    observeBearings(f, res, injectFrom);
  auto t0 = Clock::now();
  propagateTo(f.t);
  if (corrector_.enabled()) corrector_.endFrame(s.odo, f.t, odometryAt(f.t));
  res.odometry_correction = OdometryCorrector::result(s.odo, corrector_.enabled());
  res.timing.predict_ms += msSince(t0);

  if (keepParticles_) {
    res.particles_before = s.particles;
    res.weights_before = filter_.normalizedWeights();
  }
  res.n_eff = filter_.nEff();
  res.n_eff_ratio = s.particles.empty() ? 0.0 : res.n_eff / static_cast<double>(s.particles.size());
  // The estimate is taken before resampling (resampling only adds noise to it).
  res.estimate = filter_.estimate();
  // Map mode: the corrector's window pose, from the estimate when it has none (start, lost).
  if (corrector_.enabled()) corrector_.anchor(s.odo, res.estimate.mean, &res.estimate.cov);

  t0 = Clock::now();
  const double rMin = o_.mcl_inject_range_min, rMax = o_.mcl_inject_range_max;
  const BearingSensor& bs = sensor_;
  auto inject = [&](Rng& r, Pose2* q) {
    if (modes_.inject != MclModes::Inject::Observation || injectFrom.empty()) return false;
    const MclBearing& b = injectFrom[r.below(injectFrom.size())];
    const double range = r.uniform(rMin, rMax);
    const double phi = r.uniform(0.0, kTwoPi);
    const double px = b.landmark.x() + range * std::cos(phi);
    const double py = b.landmark.y() + range * std::sin(phi);
    // Direction robot -> landmark in the x-axis convention, minus the bearing, is the
    // sensor axis; beta = axis - pi/2 - yaw.
    const double dir = std::atan2(b.landmark.y() - py, b.landmark.x() - px);
    const double beta = wrapTwoPi(dir - b.bearing_rad - 0.5 * kPi - bs.yaw_rad);
    *q = {px, py, beta};
    return true;
  };
  int injected = 0;
  res.resampled = filter_.finishFrame(bounds_, inject, &injected);
  res.injected = injected;
  res.timing.resample_ms = msSince(t0);
  res.w_slow = s.w_slow;
  res.w_fast = s.w_fast;
  res.particle_count = s.particles.size();
  if (keepParticles_) {
    res.particles_after = s.particles;
    res.weights_after = filter_.normalizedWeights();
  }
  res.t = s.t;
  res.ground_truth = trackAt(data_.groundTruthTrack(), res.t);
  if (!res.ground_truth && std::fabs(res.t - f.t) < 1e-9) res.ground_truth = f.ground_truth;
  for (auto& p : res.pairs) {
    const Landmark& l = *map_.find(p.landmark_id);
    if (!cameraMode()) {
      p.predicted = sensor_.bearing(res.estimate.mean, l.position.head<2>());
      continue;
    }
    // Camera pairs: u predicted from the estimate; correct when the landmark projects from the
    // ground truth within kMclTruePairPx of the feature.
    const Eigen::Vector2d zuv(res.keypoints[static_cast<std::size_t>(p.observation)].pt.x,
                              res.keypoints[static_cast<std::size_t>(p.observation)].pt.y);
    Eigen::Vector2d uv;
    if (projectWorldPoint(camera_, mount_, res.estimate.mean, l.position, &uv))
      p.predicted = uv.x();
    if (res.ground_truth && projectWorldPoint(camera_, mount_, *res.ground_truth, l.position, &uv) &&
        (uv - zuv).norm() <= kMclTruePairPx)
      p.true_landmark_id = p.landmark_id;
  }
  s.next_frame = k + 1;
  res.timing.total_ms = msSince(tStart);
  return res;
}

MclRunSummary runLocalization(MclLocalizer& loc,
                              const std::function<RunControl(const MclFrameResult&)>& each) {
  MclRunSummary s;
  double se = 0.0;
  long ne = 0;
  while (!loc.done()) {
    const MclFrameResult r = loc.step();
    ++s.frames;
    s.t.push_back(r.t);
    s.estimate.push_back(r.estimate.mean);
    double e = std::numeric_limits<double>::quiet_NaN();
    if (r.ground_truth) {
      e = std::hypot(r.estimate.mean.x - r.ground_truth->x, r.estimate.mean.y - r.ground_truth->y);
      se += e * e;
      ++ne;
    }
    s.error_m.push_back(e);
    s.n_eff_ratio.push_back(r.n_eff_ratio);
    s.total_ms.push_back(r.timing.total_ms);
    for (const auto& p : r.pairs) {
      ++s.associations;
      if (p.landmark_id == p.true_landmark_id) ++s.associations_correct;
    }
    if (each && each(r) == RunControl::Stop && !loc.done()) {
      s.stopped = true;
      break;
    }
  }
  s.rmse_m = ne ? std::sqrt(se / static_cast<double>(ne)) : std::numeric_limits<double>::quiet_NaN();
  return s;
}

double rmseFrom(const MclRunSummary& s, std::size_t from) {
  double se = 0.0;
  long n = 0;
  for (std::size_t k = from; k < s.error_m.size(); ++k) {
    if (std::isnan(s.error_m[k])) continue;
    se += s.error_m[k] * s.error_m[k];
    ++n;
  }
  return n ? std::sqrt(se / static_cast<double>(n)) : std::numeric_limits<double>::quiet_NaN();
}

long lockOnFrame(const MclRunSummary& s, double thresh_m, double hold_s) {
  const std::size_t n = s.error_m.size();
  std::size_t start = 0;
  bool in = false;
  for (std::size_t k = 0; k < n; ++k) {
    const bool ok = !std::isnan(s.error_m[k]) && s.error_m[k] < thresh_m;
    if (!ok) {
      in = false;
      continue;
    }
    if (!in) {
      in = true;
      start = k;
    }
    if (s.t[k] - s.t[start] >= hold_s) return static_cast<long>(start);
  }
  return -1;
}

}  // namespace monoscope
