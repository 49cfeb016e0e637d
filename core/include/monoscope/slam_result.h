// What FastSLAM returns: per frame (SlamFrameResult, also the session's FrameResult) and per
// run (SlamRunSummary), with the pieces they carry (pairs, timings, the camera association's
// detail, the smoothed estimate).
//
//   SlamFrameResult r = runner.stepNext();   // slam_runner.h
//   r.mean.mean, r.best_path, r.map, r.pairs, r.candidates ...
//   SlamRunSummary s = runSlam(runner);      // the whole run
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/features.h"
#include "monoscope/geometry.h"
#include "monoscope/matching.h"
#include "monoscope/odometry_correction.h"
#include "monoscope/session.h"
#include "monoscope/slam_histogram.h"
#include "monoscope/slam_map.h"
#include "monoscope/slam_state.h"

namespace monoscope {

struct SlamRefineSummary;  // slam_refine.h

// A matched observation of a frame.
struct SlamPair {
  int observation = -1;    // index in the frame's bearing list
  int landmark_id = -1;
  int true_landmark_id = -1;  // the log's id (ids dropped: for evaluation only)
  double measured = 0.0;   // rad (camera logs: the feature's u, px)
  double predicted = 0.0;  // rad, from the best particle (landmarks) or the mean (candidates)
  // Camera logs: the feature's position and the prediction from the weighted-mean pose (px).
  Eigen::Vector2d measured_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  enum Kind { Landmark, Candidate, NewCandidate } kind = Landmark;
};

struct SlamTiming {
  double predict_ms = 0, update_ms = 0, init_ms = 0, resample_ms = 0, total_ms = 0;
  double extract_ms = 0;    // camera logs: feature extraction (inside total, not in the others)
  double associate_ms = 0;  // camera logs: prediction and the Hungarian assignment
};

// Camera logs: one frame's features, the input of SlamFilter::observeFeatures.
struct SlamFeatures {
  std::vector<Eigen::Vector2d> uv;  // px
  cv::Mat descriptors;              // one row per feature, CV_32F
  std::vector<int> signs;           // Laplacian signs (+1, -1, 0), empty = unknown
  std::vector<float> response;      // detector response (strongest first for new candidates)
};

// Camera logs: what the frame's association computed (for the GUI and the tests). Rows of the
// match are the mapped landmarks in view (first) and then the candidates in view.
struct SlamMatchDetail {
  MatchInput input;                    // without descriptors
  MatchResult match;
  std::vector<int> row_ids;            // landmark or candidate id per row
  std::vector<std::uint8_t> row_is_candidate;
};

// The cloud's smoothed estimate at the end of a run (SlamFilter::smoothed, slam_smooth_temper).
// Particles that share a path node (every particle does, for the old part of the path) add
// their weights to it once.
struct SlamSmoothed {
  // Per recorded instant (the particles' paths are recorded together): the weighted mean
  // position and the circular weighted mean heading.
  std::vector<TimedPose> path;
  // Per landmark id held by any particle (id order): the weighted mean over the particles
  // holding it (their weights renormalised), the mixture's covariance, the largest observation
  // count, the heaviest holder's descriptor.
  std::vector<SlamLandmark> map;
  std::vector<double> island_weights;  // pi_k, summing to 1
};

// The most islands whose log Bayes factors go into a frame's metrics (island_bf_<k>).
inline constexpr std::size_t kSlamIslandMetricsMax = 16;

// Per-frame result for the GUI and the CLI.
struct SlamFrameResult : FrameResult {
  std::vector<Pose2> particles;   // after the update, before resampling
  std::vector<double> weights;    // normalised
  double n_eff = 0.0, n_eff_ratio = 0.0;
  bool resampled = false;         // any island resampled
  double log_evidence = 0.0;      // SlamState::log_evidence after this frame
  std::size_t best_island = 0;    // the island of the best particle (slam_islands)
  // Each island's log marginal likelihood after this frame (SlamFilter::islandLogEvidence; one
  // entry, log_evidence, without islands); -inf for an island whose particles have no mass.
  // With islands (K > 1) the frame's metrics also carry, for the GUI's islands chart:
  //   best_island      the island of the best particle (0 .. K - 1);
  //   island_margin    nats by which the leading island's log evidence exceeds the
  //                    runner-up's (>= 0; +inf when only one island has mass: not added then);
  //   island_bf_<k>    for K <= kSlamIslandMetricsMax: island k's log evidence minus the
  //                    leader's, a log Bayes factor in nats (<= 0; not added when -inf).
  std::vector<double> island_log_evidence;
  std::size_t best = 0;           // index of the best particle (before resampling)
  Pose2 best_pose;
  SlamPath best_path;             // the best particle's whole path (shared nodes)
  SlamEstimate mean;              // weighted mean (also FrameResult::estimate)
  std::size_t landmark_count = 0; // in the best particle's map
  std::size_t candidate_count = 0;
  std::vector<SlamCandidate> candidates;  // every candidate's histogram, after this frame
  std::vector<SlamLandmark> map;          // the best particle's map
  std::vector<int> converged_ids;         // candidates that became landmarks this frame
  std::vector<SlamPair> pairs;
  int observations = 0;
  std::optional<Pose2> ground_truth;
  SlamTiming timing;
  // Camera logs only (empty otherwise): the frame's keypoints and the association's detail.
  std::vector<cv::KeyPoint> keypoints;
  SlamMatchDetail match;
  // Camera logs with slam_refine on, the last frame only: the bundle adjustment of the whole
  // run (slam_refine.h), from this frame's best path and map.
  std::shared_ptr<const SlamRefineSummary> refined;
  // The last frame only: the cloud's smoothed estimate (SlamFilter::smoothed with
  // slam_smooth_temper; camera logs: without deleted landmarks).
  std::shared_ptr<const SlamSmoothed> smoothed;
  // The odometry correction's estimate after this frame (enabled = odometry_correction on);
  // also in metrics as odo_turn_scale, odo_drift_rad_per_m, odo_objective when on.
  OdometryCorrectionResult odometry_correction;
  // Facets for the views (session.h; slam_result_facets.cpp). series(): the islands' typed
  // series (best_island, island_margin, island_bf per island) as island_log_evidence says.
  ParticleCloudFacet particleCloud() const override;
  std::optional<AssociationFacet> association() const override;
  std::optional<std::vector<MapPointEstimate>> estimatedMap() const override;
  std::vector<int> matchedLandmarks() const override;
  std::optional<std::vector<CandidateFacet>> landmarkCandidates() const override;
  std::vector<int> convertedCandidates() const override { return converged_ids; }
  std::vector<TrajectoryFacet> wholeRunEstimates() const override;
  std::vector<SeriesValue> series() const override;
};

// A whole run, for the CLI, tests and docs (runSlam, slam_runner.h).
struct SlamRunSummary {
  std::vector<TimedPose> mean_track;   // weighted mean per frame
  std::vector<TimedPose> best_path;    // the final best particle's path
  std::vector<SlamLandmark> map;       // the final best particle's map
  std::shared_ptr<const SlamRefineSummary> refined;  // the last frame's (slam_refine), or null
  std::shared_ptr<const SlamSmoothed> smoothed;      // the last frame's (slam_smooth_temper)
  std::size_t frames = 0;              // frames processed
  bool stopped = false;                // the callback ended the run before the log's end: the
                                       // map and path are the last frame's, no refinement
};

}  // namespace monoscope
