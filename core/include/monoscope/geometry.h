// Monoscope: planar poses and angles.
//
//   Pose2 p(1.0, 2.0, 0.5);                 // x, y (m), beta (rad)
//   Pose2 q = p.compose(side, forward, rot);  // one FSR step (motion.h)
//   double a = wrapPi(angle);                // into (-pi, pi]
//
// Convention (Figure 2 of "Localization and mapping using a single-perspective camera", IJRST
// 2012): beta = 0 means the robot faces +y, and beta grows counter-clockwise (right-handed
// frame). The robot's forward unit vector is (-sin beta, cos beta); its "sideward" axis, as
// the forward-sideward-rotate model uses it, is (cos beta, sin beta), the robot's right-hand
// side. The usual x-axis heading theta converts as beta = theta - pi/2. Metres and radians
// everywhere inside; degrees only at the user interface.
#pragma once

#include <cmath>

namespace monoscope {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

inline double deg2rad(double d) { return d * (kPi / 180.0); }
inline double rad2deg(double r) { return r * (180.0 / kPi); }

// Wraps an angle to (-pi, pi]. Used for relative rotations: a small clockwise turn stays a
// small negative angle instead of becoming nearly 2 pi.
inline double wrapPi(double a) {
  if (a > -kPi && a <= kPi) return a;
  a = std::fmod(a, kTwoPi);            // (-2pi, 2pi)
  if (a <= -kPi) a += kTwoPi;
  else if (a > kPi) a -= kTwoPi;
  return a;
}

// Wraps an angle to [0, 2pi). Used for absolute headings.
inline double wrapTwoPi(double a) {
  if (a >= 0.0 && a < kTwoPi) return a;
  a = std::fmod(a, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  if (a >= kTwoPi) a = 0.0;  // fmod rounding at the boundary
  return a;
}

// Heading conversions between the x-axis convention (theta) and ours (beta).
inline double betaFromTheta(double theta) { return wrapTwoPi(theta - kPi / 2.0); }
inline double thetaFromBeta(double beta) { return wrapPi(beta + kPi / 2.0); }

struct Pose2 {
  double x = 0.0;     // m
  double y = 0.0;     // m
  double beta = 0.0;  // rad, 0 faces +y, counter-clockwise

  Pose2() = default;
  Pose2(double x_, double y_, double beta_) : x(x_), y(y_), beta(beta_) {}

  // Unit vector the robot faces.
  double forwardX() const { return -std::sin(beta); }
  double forwardY() const { return std::cos(beta); }

  // Composition: this ⊕ delta, delta given in this pose's frame as (side, forward, rot).
  Pose2 compose(double side_m, double forward_m, double rot_rad) const {
    const double s = std::sin(beta), c = std::cos(beta);
    return {x - forward_m * s + side_m * c, y + forward_m * c + side_m * s,
            wrapTwoPi(beta + rot_rad)};
  }

  bool operator==(const Pose2& o) const { return x == o.x && y == o.y && beta == o.beta; }
  bool operator!=(const Pose2& o) const { return !(*this == o); }
};

}  // namespace monoscope
