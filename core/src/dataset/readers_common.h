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

// For a log without odometry: with o.data_odometry_from_truth, sets every frame's odometry
// from the ground truth's steps (simulator.h's makeOdometry: the FSR steps with the turn-scale
// and drift bias, sampled through o.motion from o.seed) and marks the dataset synthetic (info,
// name, a warning). Every frame must have a ground-truth pose (else Error naming `truthFile`).
// Without the flag: Error "<source>: <what> has no odometry: set data_odometry_from_truth".
void odometryFromTruth(MemoryDataset& ds, const DatasetOptions& o, const std::string& source,
                       const std::string& what, const std::string& truthFile);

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
