// The estimate types both particle filters share (estimation.h).
#include "monoscope/estimation.h"

#include <cmath>

namespace monoscope {

PoseEstimate weightedPoseEstimate(const std::vector<Pose2>& poses, const std::vector<double>& w) {
  PoseEstimate e;
  if (poses.empty()) return e;
  double x = 0, y = 0, sn = 0, cs = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    x += w[i] * poses[i].x;
    y += w[i] * poses[i].y;
    sn += w[i] * std::sin(poses[i].beta);
    cs += w[i] * std::cos(poses[i].beta);
  }
  e.mean = {x, y, wrapTwoPi(std::atan2(sn, cs))};
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Eigen::Vector3d d(poses[i].x - x, poses[i].y - y, wrapPi(poses[i].beta - e.mean.beta));
    e.cov += w[i] * d * d.transpose();
  }
  return e;
}

}  // namespace monoscope
