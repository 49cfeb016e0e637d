// The sensor updates of SlamFilter (slam_filter.h), each a unit of its own: the bearing update
// (slam_bearing.cpp; its FastSLAM 2.0 proposal in slam_fastslam2.cpp) and the camera update
// (slam_camera.cpp). SlamFilter::observe / observeFeatures make one per call; it holds only
// references to the filter's members, so the filter's own interface stays small. Internal to
// core/src/slam.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "monoscope/slam_filter.h"

namespace monoscope {

// What both updates share: references to the filter's members and its own operations.
class SlamUpdateBase {
 protected:
  explicit SlamUpdateBase(SlamFilter& f)
      : f_(f), o_(f.o_), modes_(f.modes_), hist_(f.hist_), s_(f.s_) {}

  using Fs2Prior = SlamFilter::Fs2Prior;
  void normalize() { f_.normalize(); }
  SlamEstimate estimate() const { return f_.estimate(); }
  std::size_t bestParticle() const { return f_.bestParticle(); }
  Fs2Prior fs2Prior() { return f_.fs2Prior(); }
  void fs2PriorOf(std::size_t i, const Fs2Prior& pr, Pose2* mu, Eigen::Matrix3d* Sigma) const {
    f_.fs2PriorOf(i, pr, mu, Sigma);
  }
  void fs2Sample(std::size_t i, Pose2 mu, const Eigen::Matrix3d& Sigma, double logw) {
    f_.fs2Sample(i, mu, Sigma, logw);
  }

  SlamFilter& f_;
  const SlamOptions& o_;
  const SlamModes& modes_;
  const HistogramOptions& hist_;
  SlamState& s_;
};

class SlamBearingUpdate : SlamUpdateBase {
 public:
  explicit SlamBearingUpdate(SlamFilter& f) : SlamUpdateBase(f) {}

  // SlamFilter::observe: the observations of one instant, (bearing, id) pairs.
  std::vector<SlamPair> observe(const std::vector<std::pair<double, int>>& z,
                                const BearingSensor& s, std::vector<int>* converged);

 private:
  // Ids dropped (slam_association = hungarian; docs/slam.md, "Ids dropped").
  std::vector<SlamPair> observeUnknown(const std::vector<std::pair<double, int>>& z,
                                       const BearingSensor& s, std::vector<int>* converged);
  SlamCandidate makeCandidate(int id, double bearing, const BearingSensor& s,
                              const SlamEstimate& est) const;
  // FastSLAM 2.0: re-draws every pose given the observations z[j] (j in known) of mapped
  // landmarks and adds their log-likelihoods to the weights.
  void proposeFastSlam2(const std::vector<std::pair<double, int>>& z,
                        const std::vector<std::size_t>& known, const BearingSensor& s);
  void updateCandidate(SlamCandidate& c, double z, const BearingSensor& s, const SlamEstimate& e,
                       std::vector<int>* converged);
  void convert(const SlamCandidate& c, const BearingSensor& s, const SlamEstimate& e);
  // The landmark of converged candidate c into particle i's map, in its own frame (c's point
  // relative to pose e.mean moved rigidly onto particle i's pose).
  void convertInto(std::size_t i, const SlamCandidate& c, const BearingSensor& s,
                   const SlamEstimate& e);
  // Known ids: bearing b of landmark L updates particle i's EKF (within the gate) and, if weigh,
  // its weight; returns the predicted bearing.
  double updateLandmark(std::size_t i, const SlamLandmark& L, double b, const BearingSensor& s,
                        bool weigh);
  // slam_candidates = particle: observation b of id by particle i (landmark, candidate or a
  // new candidate; a landmark sighting weighs the particle if weighLandmark, i.e. unless
  // FastSLAM 2.0 did); returns the kind.
  SlamPair::Kind observeParticle(std::size_t i, double b, int id, const BearingSensor& s,
                                 bool weighLandmark, bool* converged);
  // The bearing variance of the particle weights: slam_weight_bearing_sigma^2, or
  // slam_bearing_sigma^2 when that is 0.
  double weightSig2() const {
    const double w = o_.slam_weight_bearing_sigma > 0.0 ? o_.slam_weight_bearing_sigma
                                                         : o_.slam_bearing_sigma;
    return w * w;
  }

};

class SlamCameraUpdate : SlamUpdateBase {
 public:
  explicit SlamCameraUpdate(SlamFilter& f) : SlamUpdateBase(f) {}

  // SlamFilter::observeFeatures.
  std::vector<SlamPair> observeFeatures(const SlamFeatures& z, const PinholeCamera& cam,
                                        const CameraMount& mount, const MatchOptions& mo,
                                        std::vector<int>* converged, SlamMatchDetail* detail);

 private:
  SlamCandidate makeCandidateRay(int id, const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& dir) const;
  // Reweights c's hypotheses by the pixel likelihood; returns whether it converged.
  bool updateCandidatePixel(SlamCandidate& c, const Eigen::Vector2d& uv, const PinholeCamera& cam,
                            const CameraMount& mount, const SlamEstimate& e) const;
  void convertRay(const SlamCandidate& c, const PinholeCamera& cam, const CameraMount& mount,
                  const SlamEstimate& e);
  // FastSLAM 2.0 with pixel observations (landmark id, feature position).
  void proposeFastSlam2Pixels(const std::vector<std::pair<int, Eigen::Vector2d>>& z,
                              const PinholeCamera& cam, const CameraMount& mount);

};

}  // namespace monoscope
