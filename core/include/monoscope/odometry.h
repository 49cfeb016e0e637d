// Odometry utilities of the motion room: reading a log's odometry at any time.
//
//   Pose2 o = interpolateOdometry(frameTimes, frameOdometry, t);
//
// The filters read the odometry through OdometryFeed (odometry_feed.h), which adds the delay,
// the scaling and the bounded propagation; the motion model itself is in motion.h.
#pragma once

#include <vector>

#include "monoscope/geometry.h"

namespace monoscope {

// The odometry pose at time tq (s) from per-frame times and poses: linear between the two
// frames around tq (heading along the short arc), clamped at the ends. times ascending.
// Throws Error when times is empty.
Pose2 interpolateOdometry(const std::vector<double>& times, const std::vector<Pose2>& odom,
                          double tq);

}  // namespace monoscope
