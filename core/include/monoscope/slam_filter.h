// The FastSLAM filter proper, independent of any log: N particles, each a pose, a log-weight,
// a path and a landmark map; Davison's depth histograms for new landmarks.
//
//   SlamFilter f(slamOptions, motionOptions, seed);
//   f.init(start, t);
//   f.predict(odomPrev, odomCur, dt_s);                  // the motion model (FastSLAM 1.0)
//   f.observe(bearings, sensor, &converged);             // bearing logs
//   f.observeFeatures(z, cam, mount, match, &conv, &d);  // camera logs
//   f.recordPaths(t);  SlamEstimate e = f.estimate();  f.maybeResample();
//
// The sensor updates are units of their own (SlamBearingUpdate, SlamCameraUpdate in
// core/src/slam/slam_updates.h). The modes (slam_candidates, slam_association, slam_proposal)
// are parsed once into SlamModes;
// the model, the modes and the measured figures are described in docs/slam.md. Every draw
// comes from the state's Rng in particle order: same seed, same bits. SlamRunner
// (slam_runner.h) drives a filter over a Dataset.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/matching.h"
#include "monoscope/motion.h"
#include "monoscope/slam_histogram.h"
#include "monoscope/slam_options.h"
#include "monoscope/slam_result.h"
#include "monoscope/slam_state.h"

namespace monoscope {

// The filter proper, independent of any log.
class SlamFilter {
 public:
  SlamFilter(const SlamOptions& o, const MotionOptions& m, std::uint64_t seed);
  const SlamOptions& options() const { return o_; }
  SlamState& state() { return s_; }
  const SlamState& state() const { return s_; }
  std::size_t size() const { return s_.poses.size(); }

  void init(const Pose2& start, double t);
  void predict(const Pose2& odomPrev, const Pose2& odomCur, double dt_s);
  // The observations of one instant: (bearing, id) pairs; returns the pairs made (observation
  // = index into z) and appends the ids of converged candidates.
  std::vector<SlamPair> observe(const std::vector<std::pair<double, int>>& z,
                                const BearingSensor& s, std::vector<int>* converged);
  // Camera logs: associates the frame's features with the mapped landmarks and the candidates
  // in view (one assignment for the whole cloud, from the weighted-mean pose), updates every
  // particle's matched landmarks and weights (pixel likelihood), the matched candidates'
  // histograms, and starts candidates from unmatched features (docs/slam.md, "Camera logs").
  std::vector<SlamPair> observeFeatures(const SlamFeatures& z, const PinholeCamera& cam,
                                        const CameraMount& mount, const MatchOptions& mo,
                                        std::vector<int>* converged, SlamMatchDetail* detail);
  // Appends each particle's pose at time t to its path.
  void recordPaths(double t);
  double nEff() const;
  std::vector<double> normalizedWeights() const;
  SlamEstimate estimate() const;
  std::size_t bestParticle() const;
  // Islands (slam_islands): the island of particle i, and each island's log marginal
  // likelihood (log_evidence when there is one island).
  std::size_t islandOf(std::size_t i) const;
  std::vector<double> islandLogEvidence() const;
  // The cloud's smoothed estimate (SlamSmoothed): every particle's whole path and map averaged,
  // particle i of island k weighing pi_k w_i / sum_{j in k} w_j with pi_k proportional to
  // exp(temper * E_k) (E_k = islandLogEvidence()[k]). temper = 1 is the filter's own posterior
  // over its paths; 0 weighs every island alike; with one island it is the weighted mean of the
  // particles' paths. temper in [0, 1].
  SlamSmoothed smoothed(double temper) const;
  // The candidates of particle i (slam_candidates = particle) or the shared ones.
  std::vector<SlamCandidate> candidatesOf(std::size_t i) const;
  // Resamples when N_eff / N is below the threshold; returns whether it did.
  bool maybeResample();

  // Benchmark peer: resampling deep-copies every map (no sharing).
  void setDeepCopyOnResample(bool on) { deepCopy_ = on; }
  // Replaces options from now on (particle count changes apply at init).
  void setOptions(const SlamOptions& o, const MotionOptions& m);

 private:
  void normalize();
  // The islands in use (slam_islands, at most the particle count) and the first particle of
  // island k (k = that count: the particle count).
  std::size_t islandCount() const;
  std::size_t islandBegin(std::size_t k) const;
  // Particles [b, e): the largest log-weight (*lmax) and sum_i exp(logw_i - *lmax) (*sum);
  // returns false (nothing set) when no particle there has mass.
  bool logMass(std::size_t b, std::size_t e, double* lmax, double* sum) const;
  // FastSLAM 2.0 pieces both sensor updates use (slam_fastslam2.cpp): the Gaussian prior of
  // the increments since the anchors, one particle's prior pose and covariance, and drawing its
  // pose (adding logw to its weight).
  struct Fs2Prior {
    Eigen::Vector3d mean;
    Eigen::Matrix3d C;
  };
  Fs2Prior fs2Prior();
  void fs2PriorOf(std::size_t i, const Fs2Prior& pr, Pose2* mu, Eigen::Matrix3d* Sigma) const;
  void fs2Sample(std::size_t i, Pose2 mu, const Eigen::Matrix3d& Sigma, double logw);

  // The sensor updates, units of their own over the filter's members (core/src/slam/
  // slam_updates.h: bearings in slam_bearing.cpp, camera in slam_camera.cpp).
  friend class SlamUpdateBase;

  SlamOptions o_;
  SlamModes modes_;        // o_'s choices, parsed once
  HistogramOptions hist_;  // o_'s histogram parameters
  std::unique_ptr<MotionModel> motion_;
  SlamState s_;
  bool deepCopy_ = false;
};

}  // namespace monoscope
