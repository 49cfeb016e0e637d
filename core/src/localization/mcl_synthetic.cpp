// MCL: the synthetic bearing-only log (localization.h).
#include <cmath>

#include "monoscope/error.h"
#include "monoscope/localization.h"

namespace monoscope {

namespace {

// The planned path: an ellipse about the room's centre, driven counter-clockwise.
Pose2 plannedPose(double t) {
  const double cx = 4.0, cy = 3.0, ax = 2.5, ay = 1.5, w = 0.12;  // rad/s of the parameter
  const double a = w * t;
  const double x = cx + ax * std::cos(a), y = cy + ay * std::sin(a);
  const double dx = -ax * std::sin(a), dy = ay * std::cos(a);  // tangent
  return {x, y, betaFromTheta(std::atan2(dy, dx))};
}

Pose2 turnAbout(const Pose2& p, double cx, double cy, double ang) {
  const double c = std::cos(ang), s = std::sin(ang);
  const double dx = p.x - cx, dy = p.y - cy;
  return {cx + c * dx - s * dy, cy + s * dx + c * dy, wrapTwoPi(p.beta + ang)};
}

}  // namespace

std::unique_ptr<MemoryDataset> makeSyntheticBearingLog(const SyntheticLogOptions& o) {
  if (!(o.duration_s > 0) || !(o.rate_hz > 0) || o.landmarks < 1 || o.sigma_rad < 0 ||
      o.clutter < 0)
    throw Error("makeSyntheticBearingLog: duration, rate and landmarks must be positive");
  Rng rng(o.seed);
  auto d = std::make_unique<MemoryDataset>();
  d->info_.name = "synthetic-bearings";
  d->info_.format = "memory";
  d->info_.source = "makeSyntheticBearingLog";
  BearingSensor bs;
  bs.fov_half_rad = 0.6;
  d->bearing_sensor = bs;
  LandmarkMap map;
  // Landmarks evenly along the walls of the 8 x 6 room (perimeter 28 m), slightly jittered.
  const double per = 28.0;
  for (int i = 0; i < o.landmarks; ++i) {
    double s = (i + 0.5) * per / o.landmarks + rng.uniform(-0.3, 0.3);
    s = std::fmod(s + per, per);
    double x, y;
    if (s < 8.0) { x = s; y = 0.0; }
    else if (s < 14.0) { x = 8.0; y = s - 8.0; }
    else if (s < 22.0) { x = 22.0 - s; y = 6.0; }
    else { x = 0.0; y = 28.0 - s; }
    Landmark l;
    l.id = 100 + i;
    l.position = Eigen::Vector3d(x, y, 0.0);
    l.has_height = false;
    map.landmarks.push_back(l);
  }
  d->landmark_map = map;
  const auto n = static_cast<std::size_t>(std::floor(o.duration_s * o.rate_hz)) + 1;
  Pose2 odom;  // starts at the origin
  Pose2 prevPlanned = plannedPose(0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / o.rate_hz;
    const Pose2 planned = plannedPose(t);
    if (k > 0) {
      const FsrStep st = decomposeFsr(prevPlanned, planned);
      const double f = 1.03 * st.forward_m + rng.gaussian(0.05 * std::fabs(st.forward_m));
      const double sd = st.side_m + rng.gaussian(0.05 * std::fabs(st.forward_m));
      const double r = st.rot_rad + 0.03 * std::fabs(st.forward_m) +
                       rng.gaussian(0.05 * std::fabs(st.rot_rad)) +
                       rng.gaussian(0.02 * std::fabs(st.forward_m));
      odom = odom.compose(sd, f, r);
    }
    prevPlanned = planned;
    const bool kidnapped = o.kidnap_t_s > 0 && t >= o.kidnap_t_s;
    const Pose2 truth = kidnapped ? turnAbout(planned, 4.0, 3.0, o.kidnap_dbeta) : planned;
    Frame f;
    f.t = t;
    f.odometry = odom;
    f.ground_truth = truth;
    for (const auto& l : map.landmarks) {
      const double b = bs.bearing(truth, l.position.head<2>());
      if (!bs.inView(b)) continue;
      BearingObservation z;
      z.t = t;
      z.bearing_rad = wrapPi(b + rng.gaussian(o.sigma_rad));
      z.landmark_id = l.id;
      f.bearings.push_back(z);
    }
    for (int c = 0; c < o.clutter; ++c) {
      BearingObservation z;
      z.t = t;
      z.bearing_rad = rng.uniform(-bs.fov_half_rad, bs.fov_half_rad);
      f.bearings.push_back(z);
    }
    d->ground_truth_track.push_back({t, truth});
    d->frames.push_back(std::move(f));
  }
  d->finalize();
  return d;
}

}  // namespace monoscope
