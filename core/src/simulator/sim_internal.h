// What the simulator's source files share (not part of the public API; simulator.h is).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "monoscope/simulator.h"

namespace monoscope::sim_detail {

// Photographs of Debian's opencv-doc examples, in the order walls get them.
inline constexpr const char* kPhotos[] = {"graf1.png",    "building.jpg",  "box_in_scene.png",
                               "home.jpg",     "baboon.jpg",    "fruits.jpg",
                               "starry_night.jpg", "board.jpg", "leuvenA.jpg",
                               "aero1.jpg",    "smarties.png",  "butterfly.jpg",
                               "messi5.jpg",   "orange.jpg",    "blox.jpg",
                               "stuff.jpg"};

// Intersection of the 2-D ray o + lam d with the wall's floor segment: lam (> 0), or +inf.
inline double segmentHit(const Wall& w, const Eigen::Vector2d& o, const Eigen::Vector2d& d) {
  const double ex = w.b.x() - w.a.x(), ey = w.b.y() - w.a.y();
  const double den = d.x() * ey - d.y() * ex;
  if (std::fabs(den) < 1e-12) return std::numeric_limits<double>::infinity();
  const double ax = w.a.x() - o.x(), ay = w.a.y() - o.y();
  const double lam = (ax * ey - ay * ex) / den;
  const double mu = (ax * d.y() - ay * d.x()) / den;
  return lam > 1e-9 && mu >= 0 && mu <= 1 ? lam : std::numeric_limits<double>::infinity();
}

inline double segmentDistance(const Wall& w, const Eigen::Vector2d& p) {
  const Eigen::Vector2d e = w.b - w.a;
  const double u = std::clamp((p - w.a).dot(e) / std::max(1e-18, e.squaredNorm()), 0.0, 1.0);
  return (w.a + u * e - p).norm();
}

}  // namespace monoscope::sim_detail
