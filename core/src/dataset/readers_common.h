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

// For a log without odometry: with o.data_odometry_from_truth, sets every frame's odometry
// from the ground truth's steps (simulator.h's makeOdometry: the FSR steps with the turn-scale
// and drift bias, sampled through o.motion from o.seed) and marks the dataset synthetic (info,
// name, a warning). Every frame must have a ground-truth pose (else Error naming `truthFile`).
// Without the flag: Error "<source>: <what> has no odometry: set data_odometry_from_truth".
void odometryFromTruth(MemoryDataset& ds, const DatasetOptions& o, const std::string& source,
                       const std::string& what, const std::string& truthFile);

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

namespace monoscope {
// Behind openDataset (format "kitti-raw"; docs/log-format.md, "KITTI raw drives"):
// KITTI raw drive folder (`..._drive_NNNN_sync`, docs/log-format.md, "KITTI raw"):
// * Frames: image_0N/timestamps.txt ("YYYY-MM-DD HH:MM:SS.fraction", Unix seconds), images
//   image_0N/data/%010d.png, N the first of 0..3 present (0 = the left grey camera).
// * Ground truth: the OXTS pose (oxts/data/%010d.txt, 30 values; oxts/timestamps.txt), the
//   nearest sample within data_max_time_diff_s: lat/lon Mercator-projected with the first
//   latitude's scale (KITTI's devkit), relative to the first sample; beta = yaw - pi/2.
// * Odometry: the OXTS forward velocity vf and yaw rate wu, the mean of the two samples
//   around each frame step, integrated exactly along an arc, from the first ground-truth pose.
// * Camera: P_rect_0N and S_rect_0N of calib_cam_to_cam.txt (in the folder or its parent).
//   Mount: data_camera_height_m, data_camera_pitch_rad; the camera's offset from the OXTS unit
//   is not modelled (a warning says so).
std::unique_ptr<Dataset> readKittiRaw(const std::string& dir, const DatasetOptions& o = {});
}  // namespace monoscope
