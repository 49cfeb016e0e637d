// FastSLAM's state: a copyable value holding the particles (poses, log-weights, maps, paths),
// the candidates, the camera logs' appearance and pixel log, and the RNG.
//
//   SlamState copy = filter.state();   // O(N + candidates x hypotheses): maps and paths are
//                                      // shared immutable nodes (slam_map.h)
//
// The runner's position in the log (SlamCursor, slam_runner.h) is kept beside it, not in it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "monoscope/estimation.h"
#include "monoscope/geometry.h"
#include "monoscope/rng.h"
#include "monoscope/slam_histogram.h"
#include "monoscope/slam_map.h"

namespace monoscope {

// Camera logs: a landmark's (or candidate's) appearance, shared by every particle (the
// descriptor of the feature that started it; the Laplacian sign, 0 = unknown).
struct SlamAppearance {
  std::vector<float> descriptor;
  int sign = 0;
};

// One pixel factor of a camera run (slam_refine.h): frame index, landmark id, measured
// position (px).
struct SlamObservation {
  std::size_t frame = 0;
  int landmark_id = -1;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

struct SlamRefineSummary;  // slam_refine.h

struct SlamState {
  std::vector<Pose2> poses;
  std::vector<double> logw;  // max 0 after normalisation
  std::vector<SlamMap> maps;
  std::vector<SlamPath> paths;
  std::vector<SlamCandidate> candidates;
  // slam_candidates = particle: each particle's candidates (shared immutable nodes, replaced
  // on update, so resampling copies pointers only); `candidates` is then empty.
  std::vector<std::vector<std::shared_ptr<const SlamCandidate>>> particle_candidates;
  // FastSLAM 2.0: each particle's pose at its last observation update (same order as poses).
  std::vector<Pose2> anchor;
  int next_id = 0;  // ids dropped and camera logs: the next id given to a new candidate
  // Camera logs: appearance by id (nullptr once a candidate is dropped or a landmark deleted:
  // it is no longer associated nor output); shared, immutable. attempts / hits: frames a
  // landmark was predicted in view / matched (the association is common to every particle).
  std::vector<std::shared_ptr<const SlamAppearance>> appearance;
  std::vector<int> attempts, hits;
  // Camera logs: each processed frame's pixel factors (shared, immutable), for slam_refine.
  std::vector<std::shared_ptr<const std::vector<SlamObservation>>> pixel_log;
  Rng rng{42};
  // The log of the data's marginal likelihood as the filter estimates it (WEIGHTS above), and
  // log(sum_i exp(logw_i)) of the weights as they stood when it was last brought up to date.
  double log_evidence = 0.0;
  double log_weight_sum = 0.0;
  std::uint64_t steps = 0;
};

// The weighted mean pose of the particles and their covariance (estimation.h).
using SlamEstimate = PoseEstimate;

}  // namespace monoscope
