// The simulated paths: planned trajectory, odometry and kidnapping (simulator.h).
#include <algorithm>
#include <cmath>
#include <functional>

#include "monoscope/simulator.h"

namespace monoscope {

std::vector<Pose2> makeTrajectory(const SimulatorOptions& o) {
  const double step = o.sim_speed_mps / o.sim_frame_rate_hz;
  const double total = step * (o.sim_frames - 1);
  // A dense polyline of the path, repeated until it is long enough.
  std::vector<Eigen::Vector2d> pts;
  auto appendCurve = [&](const std::function<Eigen::Vector2d(double)>& f, double a, double b,
                         int n) {
    for (int i = pts.empty() ? 0 : 1; i <= n; ++i) pts.push_back(f(a + (b - a) * i / n));
  };
  double length = 0;
  auto computeLength = [&] {
    length = 0;
    for (std::size_t i = 1; i < pts.size(); ++i) length += (pts[i] - pts[i - 1]).norm();
  };
  while (length < total + 1.0) {
    if (o.sim_trajectory == "loop") {
      appendCurve([](double s) { return Eigen::Vector2d(3.3 * std::cos(s), 2.2 * std::sin(s)); },
                  0, kTwoPi, 20000);
    } else if (o.sim_trajectory == "figure8") {
      appendCurve(
          [](double s) {
            return Eigen::Vector2d(3.6 * std::sin(s), 2.4 * std::sin(s) * std::cos(s));
          },
          0, kTwoPi, 20000);
    } else {  // corridor: there and back
      appendCurve([](double s) { return Eigen::Vector2d(s, -0.5); }, -10.0, 10.0, 4000);
      appendCurve(
          [](double s) { return Eigen::Vector2d(10.0 + 0.5 * std::cos(s), 0.5 * std::sin(s)); },
          -kPi / 2, kPi / 2, 400);
      appendCurve([](double s) { return Eigen::Vector2d(-s, 0.5); }, -10.0, 10.0, 4000);
      appendCurve(
          [](double s) { return Eigen::Vector2d(-10.0 + 0.5 * std::cos(s), 0.5 * std::sin(s)); },
          kPi / 2, 1.5 * kPi, 400);
    }
    computeLength();
  }
  std::vector<double> cum(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
  std::vector<Pose2> out;
  out.reserve(static_cast<std::size_t>(o.sim_frames));
  std::size_t j = 1;
  for (int k = 0; k < o.sim_frames; ++k) {
    const double s = step * k;
    while (j + 1 < cum.size() && cum[j] < s) ++j;
    const double u = (s - cum[j - 1]) / std::max(1e-12, cum[j] - cum[j - 1]);
    const Eigen::Vector2d p = pts[j - 1] + u * (pts[j] - pts[j - 1]);
    const Eigen::Vector2d d = pts[j] - pts[j - 1];
    out.emplace_back(p.x(), p.y(), wrapTwoPi(std::atan2(-d.x(), d.y())));
  }
  return out;
}

std::vector<Pose2> makeOdometry(const SimulatorOptions& o, const std::vector<Pose2>& truth) {
  std::vector<Pose2> odo;
  if (truth.empty()) return odo;
  odo.reserve(truth.size());
  odo.push_back(truth[0]);
  const auto model = makeMotionModel(o.motion);
  Rng rng = Rng(o.seed).split(0x0d0);
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const FsrStep st = decomposeFsr(truth[k - 1], truth[k]);
    const double rot = o.sim_turn_scale * st.rot_rad + o.sim_drift_rad_per_m * std::fabs(st.forward_m);
    const Pose2 target = odo.back().compose(st.side_m, st.forward_m, rot);
    odo.push_back(o.sim_odometry_noise ? model->sample(odo.back(), odo.back(), target, rng) : target);
  }
  return odo;
}

std::vector<Pose2> kidnapTrajectory(const SimulatorOptions& o, const std::vector<Pose2>& planned) {
  std::vector<Pose2> out = planned;
  if (o.sim_kidnap_frame < 0) return out;
  const double c = std::cos(o.sim_kidnap_dbeta_rad), s = std::sin(o.sim_kidnap_dbeta_rad);
  for (std::size_t k = static_cast<std::size_t>(o.sim_kidnap_frame); k < out.size(); ++k) {
    const Pose2& p = planned[k];
    out[k] = Pose2(c * p.x - s * p.y + o.sim_kidnap_dx_m, s * p.x + c * p.y + o.sim_kidnap_dy_m,
                   wrapTwoPi(p.beta + o.sim_kidnap_dbeta_rad));
  }
  return out;
}

}  // namespace monoscope
