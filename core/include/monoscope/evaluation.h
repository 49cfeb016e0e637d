// Monoscope: how good an estimated trajectory is. ATE (absolute trajectory error) unaligned
// and after an SE(2) alignment (Eigen's umeyama, no scale), RPE (relative pose error) per metre
// travelled, time association of ground truth and estimate, and trajectory files in the TUM
// and KITTI formats that evo and other tools read.
//
// ASSOCIATION: each estimated pose at time t is paired with the ground truth at t: linearly
// interpolated between the two ground-truth samples around t when they are at most
// eval_max_gap_s apart (eval_interpolate), else the nearest ground-truth sample within
// eval_max_time_diff_s; estimated poses with neither are left out (EvaluationResult::matched
// counts the pairs).
//
// ATE: the RMSE (and mean, median, max) of the position differences |p_est - p_gt| over the
// pairs. Unaligned: as given. Aligned: after the rigid 2-D motion (rotation + translation) that
// best maps the estimated positions onto the ground truth in the least-squares sense
// (Umeyama 1991); the heading errors are taken after the same rotation.
//
// RPE per metre: for every pair i, the first later pair j at which the ground truth has
// travelled at least eval_rpe_delta_m (path length); the error of the relative motion,
// E = (gt_i^-1 gt_j)^-1 (est_i^-1 est_j), gives |translation(E)| / d_ij (m/m) and
// |rotation(E)| / d_ij (rad/m), where d_ij is the ground-truth path length from i to j.
// Reported as RMSE and mean over all segments. RPE does not depend on the alignment.
//
// FILES. TUM: "t x y z qx qy qz qw" per line. A Pose2 is written with z = 0 and the rotation
// about +z by theta = beta + pi/2: the body's x axis is the robot's forward axis (the ROS and
// evo convention), so evo's plots show the robot's heading. KITTI: the 3x4 matrix [R | t] row by
// row (12 numbers, no time), same rotation. Readers accept TUM (8 columns), native
// "t x y beta" (4 columns) and KITTI (12 columns; times are the line indices).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "monoscope/dataset.h"
#include "monoscope/geometry.h"
#include "monoscope/params.h"

#define MONOSCOPE_EVALUATION_PARAMS(REAL, INT, BOOL, CHOICE)                                   \
  REAL(eval_max_time_diff_s, 0.02, 0.0, 10.0, "s",                                             \
       "Evaluation: largest time difference when an estimate is paired with the nearest "      \
       "ground-truth sample")                                                                   \
  BOOL(eval_interpolate, true,                                                                  \
       "Evaluation: interpolate the ground truth at the estimate's time when samples are "     \
       "around it")                                                                             \
  REAL(eval_max_gap_s, 0.5, 0.0, 10.0, "s",                                                    \
       "Evaluation: largest gap between ground-truth samples that is interpolated across")     \
  REAL(eval_rpe_delta_m, 1.0, 0.01, 1000.0, "m",                                               \
       "Evaluation: path length of the segments of the relative pose error")

namespace monoscope {

struct EvaluationOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_EVALUATION_PARAMS)

  static ParamModule paramModule();
  static EvaluationOptions fromParams(const ParamSet& p);
  bool IsValid(std::string* why) const;
};

struct PosePair {
  double t = 0.0;
  Pose2 gt;
  Pose2 est;
};

// Pairs every estimated pose with the ground truth at its time (see the top).
std::vector<PosePair> associate(const std::vector<TimedPose>& gt, const std::vector<TimedPose>& est,
                                const EvaluationOptions& o = {});

struct ErrorStats {
  double rmse = 0.0, mean = 0.0, median = 0.0, max = 0.0;
};

struct EvaluationResult {
  std::size_t gt_poses = 0, est_poses = 0, matched = 0;
  double gt_length_m = 0.0;  // ground-truth path length over the pairs

  ErrorStats ate_m;            // unaligned positions
  ErrorStats ate_aligned_m;    // after the SE(2) alignment
  ErrorStats heading_rad;      // |wrapPi(beta_est - beta_gt)|, unaligned
  ErrorStats heading_aligned_rad;
  double align_rotation_rad = 0.0;                                 // est -> gt
  Eigen::Vector2d align_translation_m = Eigen::Vector2d::Zero();  // est -> gt

  double rpe_delta_m = 0.0;
  std::size_t rpe_segments = 0;
  ErrorStats rpe_trans_m_per_m;
  ErrorStats rpe_rot_rad_per_m;

  // Per pair, in time order (for plots): time, unaligned and aligned position error.
  std::vector<double> t;
  std::vector<double> error_m;
  std::vector<double> error_aligned_m;
};

// Throws Error when fewer than 2 poses can be paired.
EvaluationResult evaluateTrajectory(const std::vector<TimedPose>& gt,
                                    const std::vector<TimedPose>& est,
                                    const EvaluationOptions& o = {});
// The alignment alone: the rotation and translation mapping `est` positions onto `gt`
// (Eigen::umeyama without scale); pairs given in order. Needs >= 2 pairs.
void alignSe2(const std::vector<PosePair>& pairs, double* rotation_rad, Eigen::Vector2d* translation_m);
Pose2 applySe2(const Pose2& p, double rotation_rad, const Eigen::Vector2d& translation_m);

// Trajectory files.
void writeTumTrajectory(const std::string& path, const std::vector<TimedPose>& poses);
void writeKittiTrajectory(const std::string& path, const std::vector<TimedPose>& poses);
// Reads TUM (8 columns), native (4) or KITTI (12) lines; '#' comments. A 3-D rotation is
// projected on the floor: beta is the heading of the body's x axis minus pi/2 (the inverse of
// the writers). Throws Error file:line (malformed lines, NaN, times going backwards, a
// non-unit quaternion, mixed column counts).
std::vector<TimedPose> readTrajectory(const std::string& path);

}  // namespace monoscope
