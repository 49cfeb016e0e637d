// Bundle adjustment of a finished camera-log SLAM run (slam_refine): the best particle's path
// and map are the start of a Levenberg-Marquardt solve (levenberg_marquardt.h) of the
// full-SLAM objective over the same data: every associated pixel with a Huber loss, the
// odometry steps, a weak prior at each filter landmark; the first pose held. The landmarks are
// eliminated (Schur complement); a run longer than max_window_frames is solved in overlapping
// windows, so time and memory stay bounded. An estimate the objective rates worse than the
// start is never returned (SlamRefineSummary::note). Deterministic, single-threaded.
//
//   SlamRefineSummary r = refineSlamRun(dataset, params, runSummary, observations, progress);
//   // or refineSlam(path, odometry, map, observations, cam, mount, motion, options, progress)
//   // progress(const SlamRefineIteration&) after each iteration; return false to stop
//
// SlamRunner runs it at the last frame when slam_refine is on (SlamRunner::setRefineProgress).
// The objective, the solver, the windows and the measured figures: docs/refine.md.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/geometry.h"
#include "monoscope/levenberg_marquardt.h"
#include "monoscope/motion.h"
#include "monoscope/slam_result.h"

namespace monoscope {

struct SlamRefineOptions {
  int max_iterations = 30;              // Levenberg-Marquardt iterations, >= 1
  double pixel_sigma_px = 2.0;          // image-position standard deviation per axis (px), > 0
  double huber_k = 3.0;                 // Huber threshold in sigmas of a 2-D residual, > 0
  double odometry_floor_m = 0.002;      // least standard deviation of a step's translation (m), > 0
  double odometry_floor_rad = 0.002;    // least standard deviation of a step's rotation (rad), > 0
  double landmark_prior_sigma_m = 1.0;  // weak prior at the filter's landmark (m), > 0
  int min_observations = 2;             // pixel factors a landmark needs to be refined, >= 2
  double relative_tolerance = 1e-6;     // stop when a kept step lowers the cost by less (0..1)
  // Frames solved at once, >= 8. A longer run is solved in windows of this many frames, each
  // overlapping the one before by a quarter, first to last; the frames and landmarks outside
  // the window held, each window's correction carried onto the frames after it (docs/refine.md:
  // time and memory per window are bounded by it).
  std::size_t max_window_frames = 1000;
  // Windows with more frames than this are solved with a dense Cholesky factorization, the
  // others with a sparse one (a revisited scene couples most frames; docs/refine.md), >= 0.
  std::size_t max_sparse_frames = 400;
  bool IsValid(std::string* why) const;
};

struct SlamRefineSummary {
  std::vector<TimedPose> path;       // one pose per frame
  std::vector<SlamLandmark> map;     // same landmarks and order as the input map
  double initial_cost = 0.0;         // the objective at the filter's estimate
  double final_cost = 0.0;
  int iterations = 0;                // Levenberg-Marquardt iterations run
  int steps_kept = 0;
  std::size_t observations = 0;      // pixel factors used
  std::size_t outliers = 0;          // of them beyond the Huber threshold at the end
  std::size_t landmarks_refined = 0; // landmarks with >= min_observations factors
  std::size_t windows = 0;           // solves (1 unless the run is longer than a window)
  // Windows whose correction was carried onto the frames after them (a rigid motion of the
  // not yet refined frames and landmarks, kept when it lowers the objective).
  std::size_t windows_carried = 0;
  // "converged" (every window), or the first other reason of a window: "max iterations",
  // "no decrease", "aborted" (the windows after it are not solved).
  std::string termination;
  // Empty, or why the filter's estimate was handed back unchanged (the refinement would have
  // raised the objective).
  std::string note;
};

// Progress after each Levenberg-Marquardt iteration (levenberg_marquardt.h) of a window;
// return false to stop (termination "aborted": the best estimate so far is returned, later
// windows keep the filter's estimate moved by the corrections carried from the windows before).
struct SlamRefineIteration : LmIteration {
  std::size_t window = 0, windows = 1;       // the window solved, of how many
  std::size_t first_frame = 1, end_frame = 1;  // its frames [first_frame, end_frame)
};
using SlamRefineProgress = std::function<bool(const SlamRefineIteration&)>;

// path[k] is frame k's pose, odometry[k] its odometry pose (same size, >= 2). Throws Error on
// invalid options, mismatched sizes, or an observation naming a frame beyond the path.
SlamRefineSummary refineSlam(const std::vector<TimedPose>& path, const std::vector<Pose2>& odometry,
                             const std::vector<SlamLandmark>& map,
                             const std::vector<SlamObservation>& observations,
                             const PinholeCamera& cam, const CameraMount& mount,
                             const MotionOptions& motion, const SlamRefineOptions& options,
                             const SlamRefineProgress& progress = {});

// The pixel factors of one frame's result: its landmark and candidate sightings, the features
// that started candidates included (SlamFrameResult::pairs with their measured pixel).
void appendSlamObservations(const SlamFrameResult& f, std::vector<SlamObservation>* out);

// SlamRunner runs this at the last frame of a camera log when slam_refine is on
// (SlamFrameResult::refined, SlamRunSummary::refined), from SlamState::pixel_log.
// refineSlam for a run of runSlam over camera log d with parameters p: the path is the run's
// best path, the odometry d's at each frame time minus slam_odom_delay_s, through
// slam_odom_scale_for / _rot (the odometry correction's estimate is not applied), the motion
// noise p's, pixel_sigma_px = slam_pixel_sigma, max_iterations = slam_refine_iterations.
// observations: appendSlamObservations of every frame. Throws Error when the run's path and
// the log's frames differ in number.
SlamRefineSummary refineSlamRun(const Dataset& d, const ParamSet& p, const SlamRunSummary& run,
                                const std::vector<SlamObservation>& observations,
                                const SlamRefineProgress& progress = {});

// The forward-sideward-rotate increment (side, forward, rot) from pose a to pose b, and its
// optional Jacobians with respect to (x, y, beta) of a and of b (for the tests).
Eigen::Vector3d fsrIncrement(const Pose2& a, const Pose2& b, Eigen::Matrix3d* J_a = nullptr,
                             Eigen::Matrix3d* J_b = nullptr);

}  // namespace monoscope
