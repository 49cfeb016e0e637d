// Helpers the readers share.
#pragma once

#include <optional>
#include <vector>

#include "monoscope/dataset.h"

namespace monoscope::detail {

// The pose at time t, linearly interpolated in x, y and (the shorter way round) beta between
// the two samples around t; nullopt when t is outside the track or the two samples are more
// than maxGap_s apart. The track is sorted by time.
std::optional<Pose2> interpolatePose(const std::vector<TimedPose>& track, double t,
                                     double maxGap_s);

}  // namespace monoscope::detail
