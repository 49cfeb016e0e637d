// Davison's depth histogram (ICCV 2003): a candidate landmark as hypotheses along a ray, used
// by both sensors (bearing logs: a ray in the floor plane; camera logs: a 3-D ray).
//
//   HistogramOptions h = HistogramOptions::from(slamOptions);
//   SlamCandidate c;  c.origin = ...;  c.direction_rad = ...;   // or ray3d, origin3, dir3
//   setDepthHypotheses(h, &c);                 // h.count hypotheses, equal weights
//   std::vector<double> lw = ...;              // log(weight_k) + log-likelihood of hypothesis k
//   if (reweightHistogram(h, c, lw)) ...       // pruned, renormalised; true = converges
//
// Hypotheses lie in [min_depth_m, max_depth_m], uniform in depth or in inverse depth
// (spacing). The weights are likelihoods; the depth statistics (mean_depth_m, sigma_depth_m)
// and the conversion rule put the prior `prior` on them (docs/slam.md, "Landmark
// initialization").
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "monoscope/slam_options.h"

namespace monoscope {

// A candidate landmark: Davison's depth histogram along a ray.
struct SlamCandidate {
  int id = -1;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // sensor position at the first sighting
  double direction_rad = 0.0;                        // ray direction, x-axis convention
  std::vector<double> depth_m;                       // hypotheses along the ray
  std::vector<double> weight;                        // normalised over the alive ones
  std::vector<std::uint8_t> pruned;                  // 1 = pruned
  int frames = 0;                                    // observations since creation
  double mean_depth_m = 0.0, sigma_depth_m = 0.0;
  int alive = 0;
  // Camera logs: the ray is 3-D (origin3 = the camera centre, dir3 a unit vector, world);
  // origin and direction_rad are then its floor-plane projection. missed = consecutive frames
  // without a match.
  bool ray3d = false;
  Eigen::Vector3d origin3 = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir3 = Eigen::Vector3d::UnitX();
  int missed = 0;
  // The world point at depth d along the ray (z = 0 for bearing-only candidates).
  Eigen::Vector3d point(double d) const {
    if (ray3d) return origin3 + d * dir3;
    return {origin.x() + d * std::cos(direction_rad), origin.y() + d * std::sin(direction_rad), 0.0};
  }
};

// The histogram's parameters (from the slam_hyp_* and slam_init_* parameters).
struct HistogramOptions {
  enum class Spacing { Uniform, Inverse };   // slam_hyp_spacing
  enum class Prior { Depth, Log, Spacing };  // slam_hyp_prior
  int count = 100;              // hypotheses per candidate, >= 2
  double min_depth_m = 0.5;     // nearest hypothesis (m), > 0
  double max_depth_m = 5.0;     // farthest hypothesis (m), > min_depth_m
  Spacing spacing = Spacing::Uniform;
  Prior prior = Prior::Depth;
  double prune = 0.01;          // a weight below this times the largest is pruned, [0, 1]
  double init_ratio = 0.3;      // converges when sigma_depth / mean_depth is below this
  int init_min_hyps = 20;       // hypotheses that must survive to converge
  bool init_bounded = false;    // converges only once the farthest hypothesis is pruned
  // Throws Error naming the parameter for a choice outside its values.
  static HistogramOptions from(const SlamOptions& o);
};

// Fills c's hypotheses (depth_m, equal weights, none pruned) and its depth statistics.
void setDepthHypotheses(const HistogramOptions& h, SlamCandidate* c);
// Prior mass of hypothesis k under h.prior: 1, its cell's width in depth, or that width over
// its depth.
double histogramPriorMass(const HistogramOptions& h, const SlamCandidate& c, std::size_t k);
// c's mean_depth_m and sigma_depth_m from its alive hypotheses under h.prior.
void histogramStatistics(const HistogramOptions& h, SlamCandidate& c);
// Sets c's alive weights to exp(lw[k]) renormalised (lw: log-weights, -inf = impossible),
// prunes, updates the statistics; returns whether c meets the conversion rule.
bool reweightHistogram(const HistogramOptions& h, SlamCandidate& c, const std::vector<double>& lw);

}  // namespace monoscope
