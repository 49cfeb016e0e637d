// Monoscope: frame-to-frame matching on a real image sequence, scored against epipolar truth.
//
//   SequenceMatchSummary s = evaluateSequenceMatching(dataset, params, options);
//
// For each pair of frames (a, a + 1) of a log with images, odometry and ground truth, frame a's
// features are predicted into frame a + 1 from the odometry alone (a depth prior along each
// ray, through motion-model samples: predictNextFrame), every matcher of matching.h is run,
// gated and ungated, and a match is correct when its Sampson distance to the ground truth's
// epipolar geometry is below sampson_threshold_px. The protocol and the KITTI figures are in
// docs/real-images.md.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/match_eval.h"
#include "monoscope/matching.h"
#include "monoscope/motion.h"
#include "monoscope/params.h"
#include "monoscope/rng.h"

namespace monoscope {

struct SequenceMatchOptions {
  std::string extractor = "surf";  // surf, usurf, sift
  int max_features = 1000;         // per image, [1, 100000]
  double min_depth_m = 3.0;        // depth prior, (0, max_depth_m)
  double max_depth_m = 100.0;
  int depth_hypotheses = 16;     // [2, 1000]
  int pose_samples = 16;         // [1, 1000]
  double meas_sigma_px = 1.0;    // >= 0
  double sampson_threshold_px = 2.0;  // > 0
  double min_baseline_m = 0.05;       // >= 0
  int max_pairs = 0;                  // 0 = all
  std::uint64_t seed = 42;

  bool IsValid(std::string* why) const;
};

// The prediction of a's features in b (see the top). `index[k]` is the keypoint of a behind
// landmark k of the returned input; the input's features are all of b's.
struct PredictedPair {
  MatchInput input;
  std::vector<int> landmark_index;
  std::vector<Eigen::Vector2d> landmark_px;  // in image a
};
PredictedPair predictNextFrame(const ImageFeatures& a, const ImageFeatures& b,
                               const PinholeCamera& cam, const CameraMount& mount,
                               const Pose2& odomA, const Pose2& odomB, const MotionModel& model,
                               const SequenceMatchOptions& o, Rng& rng);

// The camera-to-world pose of a frame's ground truth: camera_pose_3d, else the planar pose
// through the mount (world z up). False when the frame has no ground truth.
bool frameCameraPose(const Frame& f, const CameraMount& mount, Eigen::Matrix3d* R,
                     Eigen::Vector3d* c);
// F with x_b^T F x_a = 0 for cameras a, b (camera-to-world R, centre c), the same intrinsics.
Eigen::Matrix3d fundamentalMatrix(const PinholeCamera& cam, const Eigen::Matrix3d& Ra,
                                  const Eigen::Vector3d& ca, const Eigen::Matrix3d& Rb,
                                  const Eigen::Vector3d& cb);
// The Sampson distance (px) of the pair (xa, xb) to F's epipolar constraint.
double sampsonDistancePx(const Eigen::Matrix3d& F, const Eigen::Vector2d& xa,
                         const Eigen::Vector2d& xb);

struct SequenceMatchRow {
  std::string matcher;
  bool gated = false;  // the hungarian always is; a baseline with match_gate_baselines
  long returned = 0, correct = 0;
  double precision = 0.0;          // correct / returned (0 when nothing returned)
  double matches_per_frame = 0.0;  // returned / pairs
  double correct_per_frame = 0.0;
};

struct SequenceMatchSummary {
  std::vector<SequenceMatchRow> rows;  // hungarian first, then each baseline ungated, gated
  int pairs = 0;                       // scored frame pairs
  int skipped = 0;                     // pairs skipped (no truth, no images, tiny baseline)
  double landmarks_per_frame = 0.0;    // offered (predicted inside b)
  double features_per_frame = 0.0;
};

// Progress after each pair (done, total); return false to cancel (Error "cancelled").
using SequenceProgress = std::function<bool(std::size_t, std::size_t)>;
// Throws Error when the dataset has no camera, or no pair has images, odometry and truth.
SequenceMatchSummary evaluateSequenceMatching(const Dataset& d, const ParamSet& p,
                                              const SequenceMatchOptions& o,
                                              const SequenceProgress& progress = {});

}  // namespace monoscope
