// Helpers the readers share.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "dataset/text_table.h"
#include "monoscope/dataset.h"

namespace monoscope::detail {

// The pose at time t, linearly interpolated in x, y and (the shorter way round) beta between
// the two samples around t; nullopt when t is outside the track or the two samples are more
// than maxGap_s apart. The track is sorted by time.
std::optional<Pose2> interpolatePose(const std::vector<TimedPose>& track, double t,
                                     double maxGap_s);

// Field i of a row as an int: an integer in [INT_MIN, INT_MAX]; "file:line: ..." otherwise
// (a value such as 4294967386 must not wrap to 90).
int fieldInt(const std::string& path, const TextRow& r, std::size_t i, const char* what);

// The most frames a reader makes from a time span (MRCLAM's gap filling, data_frames = rate):
// a stamp far off (e.g. 10^9 s ahead) would otherwise allocate without bound. 5 million frames
// is 11.6 days at 5 Hz or 13.9 hours at 100 Hz (docs/log-format.md).
constexpr double kMaxFramesFromTimeSpan = 5e6;
// Throws "path:lines: ..." when `frames` (made from the span t0..t1 at rate_hz) exceeds
// kMaxFramesFromTimeSpan or is not finite; `lines` names where t0 and t1 are ("lines 3 and 9").
void checkFramesFromSpan(const std::string& path, const std::string& lines, double frames,
                         double t0, double t1, double rate_hz);

// The log's first image against its camera (decoded once, at open): an image of another size
// would be projected with a calibration that does not fit. refuse: throws "list:line: ..."
// (the calibration came with the log); else a warning (an assumed default calibration).
void checkImageSize(const std::string& listPath, long line, const std::string& image,
                    const PinholeCamera& camera, bool refuse, std::vector<std::string>* warn);

}  // namespace monoscope::detail
