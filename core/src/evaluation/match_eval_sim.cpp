// Matcher evaluation on simulated sequences: the truth from the simulator's geometry, the
// prediction from a perturbed pose carried by the noisy odometry (see match_eval.h).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "monoscope/error.h"
#include "monoscope/match_eval.h"
#include "monoscope/motion.h"
#include "monoscope/rng.h"

namespace monoscope {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The first surface (wall or floor) hit by the ray from c along w (world, not unit); NaN when
// the ray hits nothing or the ceiling (above the walls).
Eigen::Vector3d firstSurface(const SimRenderer& r, const SimWorld& world, const Eigen::Vector3d& c,
                             const Eigen::Vector3d& w) {
  double t = std::numeric_limits<double>::infinity();
  if (w.z() < -1e-12) t = -c.z() / w.z();  // the floor, z = 0
  const double h = w.head<2>().norm();
  if (h > 1e-12) t = std::min(t, r.wallDistance2d(c.head<2>(), w.head<2>() / h) / h);
  if (!std::isfinite(t)) return Eigen::Vector3d::Constant(kNaN);
  const Eigen::Vector3d p = c + t * w;
  double top = 0.0;
  for (const Wall& wl : world.walls) top = std::max(top, wl.height_m);
  if (p.z() > top + 1e-9) return Eigen::Vector3d::Constant(kNaN);
  return p;
}

// True when no wall stands between the camera centre c and the point p.
bool unoccluded(const SimRenderer& r, const Eigen::Vector3d& c, const Eigen::Vector3d& p) {
  const Eigen::Vector2d d = p.head<2>() - c.head<2>();
  const double dist = d.norm();
  if (dist < 1e-6) return false;
  return r.wallDistance2d(c.head<2>(), d / dist) >= dist - 1e-3;
}

}  // namespace

std::vector<SimPair> makeSimulatedPairs(const SimulatorOptions& so, const SimPairEvalOptions& o,
                                        const ParamSet& p) {
  std::string why;
  if (!so.IsValid(&why)) throw Error("simulated matching evaluation: " + why);
  if (o.gap < 1) throw Error("simulated matching evaluation: gap must be >= 1");
  if (o.stride < 1) throw Error("simulated matching evaluation: stride must be >= 1");
  if (!(o.pose_sigma_xy_m > 0.0) || !(o.pose_sigma_rad > 0.0) || !std::isfinite(o.pose_sigma_xy_m) ||
      !std::isfinite(o.pose_sigma_rad))
    throw Error("simulated matching evaluation: pose sigmas must be finite and > 0");
  if (!(o.meas_sigma_px >= 0.0) || !std::isfinite(o.meas_sigma_px))
    throw Error("simulated matching evaluation: meas_sigma_px must be >= 0");

  const SimWorld world = makeWorld(so);
  const std::vector<Pose2> truth = makeTrajectory(so);
  const std::vector<Pose2> odom = makeOdometry(so, truth);
  const PinholeCamera cam = simulatorCamera(so);
  const CameraMount mount = simulatorMount(so);
  const SimRenderer renderer(world, cam, mount);
  const Rng base(so.seed);
  const Rng noiseBase = base.split(0x1a6e);  // the same image noise as simulateLog
  const Rng poseBase = Rng(o.seed).split(0x9053);

  const int n = static_cast<int>(truth.size());
  std::vector<ImageFeatures> feats(static_cast<std::size_t>(n));
  std::vector<bool> have(static_cast<std::size_t>(n), false);
  auto featuresOf = [&](int k) -> const ImageFeatures& {
    if (!have[static_cast<std::size_t>(k)]) {
      const cv::Mat img = renderer.render(truth[static_cast<std::size_t>(k)], so.sim_image_noise,
                                          &noiseBase, static_cast<std::uint64_t>(k));
      feats[static_cast<std::size_t>(k)] = extractImageFeatures(img, o.extractor, o.max_features, p);
      have[static_cast<std::size_t>(k)] = true;
    }
    return feats[static_cast<std::size_t>(k)];
  };

  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  P(0, 0) = P(1, 1) = o.pose_sigma_xy_m * o.pose_sigma_xy_m;
  P(2, 2) = o.pose_sigma_rad * o.pose_sigma_rad;
  const double meas2 = o.meas_sigma_px * o.meas_sigma_px;

  std::vector<SimPair> pairs;
  for (int a = 0; a + o.gap < n; a += o.stride) {
    const int b = a + o.gap;
    const ImageFeatures& fa = featuresOf(a);
    const ImageFeatures& fb = featuresOf(b);
    const Pose2& ta = truth[static_cast<std::size_t>(a)];
    const Pose2& tb = truth[static_cast<std::size_t>(b)];
    // The filter's estimate at a, carried to b by the odometry step.
    Rng rng = poseBase.split(static_cast<std::uint64_t>(a));
    const Pose2 estA(ta.x + rng.gaussian(o.pose_sigma_xy_m), ta.y + rng.gaussian(o.pose_sigma_xy_m),
                     wrapTwoPi(ta.beta + rng.gaussian(o.pose_sigma_rad)));
    const FsrStep step =
        decomposeFsr(odom[static_cast<std::size_t>(a)], odom[static_cast<std::size_t>(b)]);
    const Pose2 predB = estA.compose(step.side_m, step.forward_m, step.rot_rad);

    SimPair sp;
    sp.frame_a = a;
    sp.frame_b = b;
    const Eigen::Vector3d ca = mount.centre(ta), cb = mount.centre(tb);
    std::vector<int> rows;
    for (std::size_t k = 0; k < fa.keypoints.size(); ++k) {
      const Eigen::Vector2d uv(fa.keypoints[k].pt.x, fa.keypoints[k].pt.y);
      const Eigen::Vector3d w = mount.directionToWorld(ta, cam.unproject(uv));
      const Eigen::Vector3d X = firstSurface(renderer, world, ca, w);
      if (!X.allFinite()) continue;  // the ceiling: no 3-D point
      Eigen::Vector2d z;
      Eigen::Matrix<double, 2, 3> J;
      if (!projectWorldPoint(cam, mount, predB, X, &z, &J)) continue;
      if (!cam.inImage(z)) continue;  // predicted outside b: not looked for
      Eigen::Vector2d t;
      if (!unoccluded(renderer, cb, X) || !projectWorldPoint(cam, mount, tb, X, &t) ||
          !cam.inImage(t))
        t = Eigen::Vector2d::Constant(kNaN);
      sp.true_px.push_back(t);
      sp.input.predicted_px.push_back(z);
      sp.input.innovation_cov_px2.push_back(J * P * J.transpose() +
                                            meas2 * Eigen::Matrix2d::Identity());
      rows.push_back(static_cast<int>(k));
    }
    sp.input.landmark_desc = cv::Mat(static_cast<int>(rows.size()), fa.descriptors.cols, CV_32F);
    for (std::size_t r = 0; r < rows.size(); ++r)
      fa.descriptors.row(rows[r]).copyTo(sp.input.landmark_desc.row(static_cast<int>(r)));
    sp.input.feature_desc = fb.descriptors.clone();
    for (const auto& kp : fb.keypoints) sp.input.feature_px.emplace_back(kp.pt.x, kp.pt.y);
    const bool signs = o.extractor == "surf" || o.extractor == "usurf";
    if (signs) {
      for (int k : rows) sp.input.landmark_sign.push_back(fa.keypoints[static_cast<std::size_t>(k)].class_id);
      for (const auto& kp : fb.keypoints) sp.input.feature_sign.push_back(kp.class_id);
    }
    pairs.push_back(std::move(sp));
  }
  return pairs;
}

MatchScore scoreSimulatedPairs(const std::vector<SimPair>& pairs, const MatchOptions& mo,
                               double tolerance_px) {
  MatchScore total;
  for (const SimPair& sp : pairs) {
    const MatchResult r = matchFeatures(sp.input, mo);
    const MatchScore s = scoreMatchesAt(r, sp.true_px, sp.input.feature_px, tolerance_px);
    total.returned += s.returned;
    total.correct += s.correct;
    total.possible += s.possible;
  }
  total.precision = total.returned > 0 ? static_cast<double>(total.correct) / total.returned : 0.0;
  total.recall = total.possible > 0 ? static_cast<double>(total.correct) / total.possible : 0.0;
  return total;
}

}  // namespace monoscope
