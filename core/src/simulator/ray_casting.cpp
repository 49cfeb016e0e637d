// Ray casting in the simulated world: wall and scene hits, free space (simulator.h).
#include <algorithm>
#include <cmath>
#include <limits>

#include "monoscope/simulator.h"
#include "sim_internal.h"

namespace monoscope {

using sim_detail::segmentDistance;
using sim_detail::segmentHit;

long firstPoseOutsideFreeSpace(const SimWorld& w, const std::vector<Pose2>& path,
                               double clearance_m) {
  // Free space = inside the outer walls and outside every pillar: a ray from the point crosses
  // the walls an odd number of times (1 for the outer box, an even number per pillar). The
  // direction is an odd angle so that it does not run through panel joints.
  const Eigen::Vector2d dir(std::cos(0.3719), std::sin(0.3719));
  for (std::size_t k = 0; k < path.size(); ++k) {
    const Eigen::Vector2d p(path[k].x, path[k].y);
    int crossings = 0;
    bool near = false;
    for (const Wall& wall : w.walls) {
      if (std::isfinite(segmentHit(wall, p, dir))) ++crossings;
      if (segmentDistance(wall, p) < clearance_m) near = true;
    }
    if (near || crossings % 2 == 0) return static_cast<long>(k);
  }
  return -1;
}

bool castRayToWalls(const SimWorld& w, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Eigen::Vector3d* hit) {
  const Eigen::Vector2d d2 = dir.head<2>();
  if (d2.squaredNorm() < 1e-18) return false;
  double best = std::numeric_limits<double>::infinity();
  for (const Wall& wall : w.walls) {
    const double lam = segmentHit(wall, origin.head<2>(), d2);
    if (!(lam < best)) continue;
    const double z = origin.z() + lam * dir.z();
    if (z < 0.0 || z > wall.height_m) continue;
    best = lam;
  }
  if (!std::isfinite(best)) return false;
  if (dir.z() < 0.0 && -origin.z() / dir.z() < best) return false;  // the floor first
  if (hit) *hit = origin + best * dir;
  return true;
}

bool castRayToScene(const SimWorld& w, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Eigen::Vector3d* hit) {
  if (castRayToWalls(w, origin, dir, hit)) return true;
  if (!(dir.z() < 0.0) || origin.z() <= 0.0) return false;
  const double lam = -origin.z() / dir.z();
  const Eigen::Vector2d p = origin.head<2>() + lam * dir.head<2>();
  // On the floor only inside the walls' bounding box (the room).
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Wall& wall : w.walls)
    for (const Eigen::Vector2d& q : {wall.a, wall.b}) {
      x0 = std::min(x0, q.x());
      x1 = std::max(x1, q.x());
      y0 = std::min(y0, q.y());
      y1 = std::max(y1, q.y());
    }
  if (p.x() < x0 || p.x() > x1 || p.y() < y0 || p.y() > y1) return false;
  if (hit) *hit = origin + lam * dir;
  return true;
}

}  // namespace monoscope
