#include "dataset/readers_common.h"

#include <algorithm>

namespace monoscope::detail {

std::optional<Pose2> interpolatePose(const std::vector<TimedPose>& track, double t,
                                     double maxGap_s) {
  if (track.empty() || t < track.front().t || t > track.back().t) return std::nullopt;
  auto it = std::lower_bound(track.begin(), track.end(), t,
                             [](const TimedPose& p, double v) { return p.t < v; });
  if (it->t == t) return it->pose;
  const TimedPose& b = *it;
  const TimedPose& a = *(it - 1);
  if (b.t - a.t > maxGap_s) return std::nullopt;
  const double u = (t - a.t) / (b.t - a.t);
  return Pose2(a.pose.x + u * (b.pose.x - a.pose.x), a.pose.y + u * (b.pose.y - a.pose.y),
               wrapTwoPi(a.pose.beta + u * wrapPi(b.pose.beta - a.pose.beta)));
}

}  // namespace monoscope::detail
