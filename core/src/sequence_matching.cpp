#include "monoscope/sequence_matching.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "monoscope/error.h"

namespace monoscope {

bool SequenceMatchOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (extractor != "surf" && extractor != "usurf" && extractor != "sift")
    return fail("extractor must be surf, usurf or sift");
  if (max_features < 1 || max_features > 100000) return fail("features must be in [1, 100000]");
  if (!(min_depth_m > 0) || !(max_depth_m > min_depth_m) || !std::isfinite(max_depth_m))
    return fail("depth prior: need 0 < min depth < max depth (finite)");
  if (depth_hypotheses < 2 || depth_hypotheses > 1000) return fail("depth hypotheses: [2, 1000]");
  if (pose_samples < 1 || pose_samples > 1000) return fail("pose samples: [1, 1000]");
  if (!(meas_sigma_px >= 0) || !std::isfinite(meas_sigma_px)) return fail("meas sigma >= 0 px");
  if (!(sampson_threshold_px > 0) || !std::isfinite(sampson_threshold_px))
    return fail("Sampson threshold > 0 px");
  if (!(min_baseline_m >= 0)) return fail("minimum baseline >= 0 m");
  if (max_pairs < 0) return fail("max pairs >= 0");
  return true;
}

PredictedPair predictNextFrame(const ImageFeatures& a, const ImageFeatures& b,
                               const PinholeCamera& cam, const CameraMount& mount,
                               const Pose2& odomA, const Pose2& odomB, const MotionModel& model,
                               const SequenceMatchOptions& o, Rng& rng) {
  PredictedPair out;
  std::vector<Pose2> poses(static_cast<std::size_t>(o.pose_samples));
  for (auto& q : poses) q = model.sample(odomA, odomA, odomB, rng);
  std::vector<double> depths(static_cast<std::size_t>(o.depth_hypotheses));
  const double i0 = 1.0 / o.min_depth_m, i1 = 1.0 / o.max_depth_m;
  for (std::size_t k = 0; k < depths.size(); ++k)
    depths[k] = 1.0 / (i0 + (i1 - i0) * static_cast<double>(k) / static_cast<double>(depths.size() - 1));
  const Eigen::Vector3d centre = mount.centre(odomA);
  const std::size_t total = depths.size() * poses.size();
  const int D = a.descriptors.cols;
  std::vector<int> rows;
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    const Eigen::Vector2d uv(a.keypoints[i].pt.x, a.keypoints[i].pt.y);
    const Eigen::Vector3d ray = cam.unproject(uv);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    Eigen::Matrix2d sq = Eigen::Matrix2d::Zero();
    std::size_t n = 0;
    for (double d : depths) {
      const Eigen::Vector3d pw = centre + mount.directionToWorld(odomA, ray / ray.z() * d);
      for (const Pose2& q : poses) {
        Eigen::Vector2d p;
        if (!projectWorldPoint(cam, mount, q, pw, &p)) continue;
        sum += p;
        sq += p * p.transpose();
        ++n;
      }
    }
    if (2 * n < total) continue;
    const Eigen::Vector2d mean = sum / static_cast<double>(n);
    Eigen::Matrix2d cov = sq / static_cast<double>(n) - mean * mean.transpose();
    cov = 0.5 * (cov + cov.transpose());
    cov += (o.meas_sigma_px * o.meas_sigma_px + 1e-6) * Eigen::Matrix2d::Identity();
    if (!mean.allFinite() || !cam.inImage(mean)) continue;
    out.landmark_index.push_back(static_cast<int>(i));
    out.landmark_px.push_back(uv);
    out.input.predicted_px.push_back(mean);
    out.input.innovation_cov_px2.push_back(cov);
    out.input.landmark_sign.push_back(a.keypoints[i].class_id == 1 || a.keypoints[i].class_id == -1
                                          ? a.keypoints[i].class_id : 0);
    rows.push_back(static_cast<int>(i));
  }
  out.input.landmark_desc = cv::Mat(static_cast<int>(rows.size()), D, CV_32F);
  for (std::size_t k = 0; k < rows.size(); ++k)
    a.descriptors.row(rows[k]).copyTo(out.input.landmark_desc.row(static_cast<int>(k)));
  out.input.feature_desc = b.descriptors;
  for (const auto& kp : b.keypoints) {
    out.input.feature_px.emplace_back(kp.pt.x, kp.pt.y);
    out.input.feature_sign.push_back(kp.class_id == 1 || kp.class_id == -1 ? kp.class_id : 0);
  }
  return out;
}

bool frameCameraPose(const Frame& f, const CameraMount& mount, Eigen::Matrix3d* R,
                     Eigen::Vector3d* c) {
  if (f.camera_pose_3d) {
    *R = f.camera_pose_3d->block<3, 3>(0, 0);
    *c = f.camera_pose_3d->col(3);
    return true;
  }
  if (!f.ground_truth) return false;
  *R = mount.worldToCameraRotation(f.ground_truth->beta).transpose();
  *c = mount.centre(*f.ground_truth);
  return true;
}

Eigen::Matrix3d fundamentalMatrix(const PinholeCamera& cam, const Eigen::Matrix3d& Ra,
                                  const Eigen::Vector3d& ca, const Eigen::Matrix3d& Rb,
                                  const Eigen::Vector3d& cb) {
  // X_b = R X_a + t with R = Rb^T Ra, t = Rb^T (ca - cb); E = [t]x R; F = K^-T E K^-1.
  const Eigen::Matrix3d R = Rb.transpose() * Ra;
  const Eigen::Vector3d t = Rb.transpose() * (ca - cb);
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  const Eigen::Matrix3d Ki = K.inverse();
  return Ki.transpose() * tx * R * Ki;
}

double sampsonDistancePx(const Eigen::Matrix3d& F, const Eigen::Vector2d& xa,
                         const Eigen::Vector2d& xb) {
  const Eigen::Vector3d a(xa.x(), xa.y(), 1.0), b(xb.x(), xb.y(), 1.0);
  const Eigen::Vector3d Fa = F * a, Ftb = F.transpose() * b;
  const double e = b.dot(Fa);
  const double den = Fa.x() * Fa.x() + Fa.y() * Fa.y() + Ftb.x() * Ftb.x() + Ftb.y() * Ftb.y();
  return den > 0 ? std::fabs(e) / std::sqrt(den) : std::numeric_limits<double>::infinity();
}

SequenceMatchSummary evaluateSequenceMatching(const Dataset& d, const ParamSet& p,
                                              const SequenceMatchOptions& o,
                                              const SequenceProgress& progress) {
  std::string why;
  if (!o.IsValid(&why)) throw Error("match-sequence: " + why);
  if (!d.camera()) throw Error(d.info().source + ": the dataset has no camera");
  const PinholeCamera& cam = *d.camera();
  const CameraMount& mount = d.mount();
  const auto model = makeMotionModel(MotionOptions::fromParams(p));
  MatchOptions base = MatchOptions::fromParams(p);

  struct Variant {
    std::string matcher;
    bool gated;
  };
  std::vector<Variant> variants{{"hungarian", true}};
  for (const std::string& m : matcherNames())
    if (m != "hungarian") {
      variants.push_back({m, false});
      variants.push_back({m, true});
    }
  SequenceMatchSummary s;
  for (const auto& v : variants) s.rows.push_back({v.matcher, v.gated});

  std::size_t n = d.size() > 0 ? d.size() - 1 : 0;
  if (o.max_pairs > 0) n = std::min<std::size_t>(n, static_cast<std::size_t>(o.max_pairs));
  const Rng root(o.seed);
  ImageFeatures prev;
  std::size_t prevFrame = static_cast<std::size_t>(-1);
  double landmarks = 0, features = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Frame& fa = d.frame(k);
    const Frame& fb = d.frame(k + 1);
    Eigen::Matrix3d Ra, Rb;
    Eigen::Vector3d ca, cb;
    if (!fa.hasImage() || !fb.hasImage() || !frameCameraPose(fa, mount, &Ra, &ca) ||
        !frameCameraPose(fb, mount, &Rb, &cb) || (cb - ca).norm() < o.min_baseline_m) {
      ++s.skipped;
      if (progress && !progress(k + 1, n)) throw Error("match-sequence: cancelled");
      continue;
    }
    auto grey = [&](std::size_t j) {
      cv::Mat img = d.image(j);
      if (img.channels() != 1) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
      return img;
    };
    ImageFeatures a = prevFrame == k ? prev
                                     : extractImageFeatures(grey(k), o.extractor, o.max_features, p);
    ImageFeatures b = extractImageFeatures(grey(k + 1), o.extractor, o.max_features, p);
    Rng rng = root.split(k);
    const PredictedPair pp =
        predictNextFrame(a, b, cam, mount, fa.odometry, fb.odometry, *model, o, rng);
    const Eigen::Matrix3d F = fundamentalMatrix(cam, Ra, ca, Rb, cb);
    landmarks += static_cast<double>(pp.landmark_index.size());
    features += static_cast<double>(b.keypoints.size());
    for (std::size_t v = 0; v < variants.size(); ++v) {
      MatchOptions mo = base;
      mo.match_matcher = variants[v].matcher;
      mo.match_gate_baselines = variants[v].gated;
      const MatchResult r = matchFeatures(pp.input, mo);
      SequenceMatchRow& row = s.rows[v];
      for (const Match& m : r.matches) {
        ++row.returned;
        const Eigen::Vector2d& xa = pp.landmark_px[static_cast<std::size_t>(m.landmark)];
        const Eigen::Vector2d& xb = pp.input.feature_px[static_cast<std::size_t>(m.feature)];
        if (sampsonDistancePx(F, xa, xb) < o.sampson_threshold_px) ++row.correct;
      }
    }
    ++s.pairs;
    prev = std::move(b);
    prevFrame = k + 1;
    if (progress && !progress(k + 1, n)) throw Error("match-sequence: cancelled");
  }
  if (s.pairs == 0)
    throw Error(d.info().source + ": no frame pair with images, odometry and ground truth to "
                                  "score");
  const double np = s.pairs;
  for (auto& r : s.rows) {
    r.precision = r.returned ? static_cast<double>(r.correct) / static_cast<double>(r.returned) : 0.0;
    r.matches_per_frame = static_cast<double>(r.returned) / np;
    r.correct_per_frame = static_cast<double>(r.correct) / np;
  }
  s.landmarks_per_frame = landmarks / np;
  s.features_per_frame = features / np;
  return s;
}

}  // namespace monoscope
