// Small helpers shared by the SLAM sources (private to core/src/slam).
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace monoscope::slam_detail {

// The 2-D rotation by a (rad).
inline Eigen::Matrix2d rot2(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}

inline constexpr double kLog2Pi = 1.8378770664093453;  // log(2 pi)

}  // namespace monoscope::slam_detail
