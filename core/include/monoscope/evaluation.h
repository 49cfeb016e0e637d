// Monoscope: how good an estimated trajectory is. ATE (absolute trajectory error) unaligned
// and after an SE(2) alignment, RPE (relative pose error) per metre travelled, the time
// association of ground truth and estimate, and trajectory files (TUM, KITTI) that evo reads.
//
//   EvaluationOptions o = EvaluationOptions::fromParams(params);   // the eval_* parameters
//   EvaluationResult r = evaluateTrajectory(groundTruth, estimate, o);
//   r.ate_aligned_m.rmse; r.rpe_trans_m_per_m.rmse; r.matched;
//   writeTumTrajectory("trajectory.tum", estimate);
//
// docs/evaluation.md defines the association, the alignment, the RPE segments and the file
// conventions (TUM yaw = beta + pi/2).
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
