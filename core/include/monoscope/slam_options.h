// FastSLAM's parameters (the slam_* table) and the modes they select.
//
//   SlamOptions o = SlamOptions::fromParams(params);   // or set the fields directly
//   std::string why;  if (!o.IsValid(&why)) ...          // the ranges and the cross rules
//   SlamModes m = SlamModes::from(o);                    // the choices as enums, parsed once
//
// Each field is one row of MONOSCOPE_SLAM_PARAMS (name, default, range, unit, help); the table
// drives the GUI panel, parameter files, --set and docs/parameters.md. The filter reads the
// CHOICE parameters only through SlamModes and HistogramOptions (slam_histogram.h).
#pragma once

#include <string>

#include "monoscope/params.h"

#define MONOSCOPE_SLAM_PARAMS(REAL, INT, BOOL, CHOICE)                                         \
  INT(slam_particles, 100, 1, 100000, "", "SLAM: number of particles")                         \
  INT(slam_islands, 1, 1, 1000, "",                                                            \
      "SLAM: the particles form this many islands that resample only among themselves (each "   \
      "an independent filter of slam_particles / slam_islands); an island's particles keep "    \
      "its marginal likelihood in their weights, so the best particle and the mean come from "  \
      "the islands the data favour")                                                          \
  REAL(slam_bearing_sigma, 0.02, 1e-5, 3.0, "rad",                                             \
       "SLAM: standard deviation of a bearing error (bearing-only logs)")                      \
  REAL(slam_weight_bearing_sigma, 0.0, 0.0, 3.0, "rad",                                        \
       "SLAM: the bearing standard deviation of the particle weights alone (0 = "               \
       "slam_bearing_sigma); larger flattens the weights while the landmark EKFs, the FastSLAM " \
       "2.0 proposal and the histograms keep slam_bearing_sigma")                               \
  REAL(slam_outlier_weight, 0.05, 0.0, 0.999, "",                                              \
       "SLAM: weight of the uniform outlier term mixed with the Gaussian likelihood")          \
  REAL(slam_gate_chi2, 16.0, 0.01, 1e6, "chi2 (1 dof)",                                        \
       "SLAM: an innovation with e^2/S above this scores as an outlier and does not update "  \
       "the landmark")                                                                         \
  REAL(slam_resample_threshold, 0.5, 0.0, 1.0, "",                                             \
       "SLAM: resample (low-variance) when N_eff / N falls below this")                        \
  INT(slam_hyp_count, 100, 2, 100000, "",                                                      \
      "SLAM init: depth hypotheses per candidate (Davison's SceneLib: 100)")                   \
  REAL(slam_hyp_min_depth, 0.5, 0.01, 1000.0, "m", "SLAM init: nearest depth hypothesis")     \
  REAL(slam_hyp_max_depth, 5.0, 0.02, 10000.0, "m", "SLAM init: farthest depth hypothesis")   \
  CHOICE(slam_hyp_spacing, "uniform", "uniform|inverse",                                       \
         "SLAM init: hypotheses uniform in depth or uniform in inverse depth")                 \
  CHOICE(slam_hyp_prior, "depth", "depth|log|spacing",                                         \
         "SLAM init: the candidates' depth prior: depth = uniform in depth whatever the spacing "  \
         "(each hypothesis counts with its cell's width in the mean and spread; Davison's), "     \
         "log = uniform in log depth (the cell's width over its depth: the scale-invariant "      \
         "prior, which favours neither a larger nor a smaller map), spacing = every hypothesis "  \
         "weighs the same (with inverse spacing: uniform in inverse depth, which favours near "   \
         "depths)")                                                                               \
  REAL(slam_hyp_prune, 0.01, 0.0, 1.0, "",                                                     \
       "SLAM init: a hypothesis whose weight falls below this times the largest is pruned")   \
  REAL(slam_init_ratio, 0.3, 1e-4, 10.0, "",                                                   \
       "SLAM init: a candidate converges when sigma_depth / mean_depth is below this")         \
  INT(slam_init_min_hyps, 20, 1, 100000, "",                                                   \
      "SLAM init: hypotheses that must survive for a candidate to converge")                   \
  BOOL(slam_init_bounded, false,                                                               \
       "SLAM init: a candidate converges only once its farthest hypothesis is pruned (a "          \
       "histogram still open towards slam_hyp_max_depth is a lower bound on the depth, whose "    \
       "mean and spread the range's end sets)")                                                   \
  INT(slam_cand_max_frames, 10, 1, 100000, "",                                                 \
      "SLAM init: a candidate observed this many times without converging is dropped")         \
  REAL(slam_init_sigma_xy, 0.0, 0.0, 100.0, "m",                                               \
       "SLAM: standard deviation of the initial particles around the start, x and y")          \
  REAL(slam_init_sigma_beta, 0.0, 0.0, 10.0, "rad",                                            \
       "SLAM: standard deviation of the initial heading")                                      \
  REAL(slam_odom_delay_s, 0.0, -2.0, 2.0, "s",                                                 \
       "SLAM: the motion at time t is the odometry's at t minus this")                         \
  REAL(slam_odom_scale_for, 1.0, 0.01, 10.0, "",                                               \
       "SLAM: factor on the odometry's forward and sideward translation")                     \
  REAL(slam_odom_scale_rot, 1.0, 0.01, 10.0, "", "SLAM: factor on the odometry's rotation")    \
  REAL(slam_step_max_s, 0.25, 0.001, 100.0, "s",                                               \
       "SLAM: longest motion step; longer intervals are propagated in several steps")          \
  REAL(slam_time_sigma_xy, 0.0, 0.0, 10.0, "m/sqrt(s)",                                        \
       "SLAM: random-walk position noise per square root of a second")                         \
  REAL(slam_time_sigma_beta, 0.0, 0.0, 10.0, "rad/sqrt(s)",                                    \
       "SLAM: random-walk heading noise per square root of a second")                           \
  CHOICE(slam_candidates, "shared", "shared|particle",                                          \
         "SLAM init, bearing logs with known ids: shared = one histogram per candidate, "          \
         "updated from the weighted-mean pose; particle = one per particle, updated from that "    \
         "particle's pose, whose predictive likelihood weighs the particle")                       \
  CHOICE(slam_association, "ids", "ids|hungarian",                                              \
         "SLAM: data association: ids = the log's landmark ids, hungarian = ids dropped, "         \
         "each particle assigns the instant's bearings to its mapped landmarks by the Hungarian "  \
         "method on the bearing chi-square")                                                       \
  REAL(slam_assoc_gate_chi2, 9.0, 0.01, 1e6, "chi2 (1 dof)",                                     \
       "SLAM, ids dropped: gate of a bearing-landmark pair, and the cost of leaving a bearing "   \
       "unmatched (clutter or a new landmark)")                                                   \
  CHOICE(slam_proposal, "fastslam1", "fastslam1|fastslam2",                                      \
         "SLAM: the pose proposal: fastslam1 = the motion model, fastslam2 = measurement-informed " \
         "(each particle's pose re-drawn given the instant's observations of mapped landmarks)")    \
  REAL(slam_pixel_sigma, 2.0, 0.01, 1000.0, "px",                                                \
       "SLAM camera logs: standard deviation of an image-position error per axis")              \
  REAL(slam_weight_pixel_sigma, 4.0, 0.0, 1000.0, "px",                                          \
       "SLAM camera logs: the image-position standard deviation of the particle weights (0 = "   \
       "slam_pixel_sigma); larger flattens the weights of ~100 matches a frame, so the cloud "    \
       "does not collapse onto one particle, while the landmark EKFs keep slam_pixel_sigma")      \
  INT(slam_landmark_min_attempts, 10, 1, 1000000, "",                                           \
      "SLAM camera logs: a landmark predicted in view this many times is judged by its match "   \
      "ratio (slam_landmark_min_match_ratio)")                                                   \
  REAL(slam_landmark_min_match_ratio, 0.0, 0.0, 1.0, "",                                          \
       "SLAM camera logs: a landmark matched in fewer than this fraction of the frames it was "  \
       "predicted in view is deleted (MonoSLAM's map management; 0 = never)")                    \
  INT(slam_camera_features, 300, 0, 1000000, "",                                                 \
      "SLAM camera logs: the strongest this many U-SURF keypoints per frame are used (0 = all)") \
  INT(slam_camera_new_max, 20, 0, 100000, "",                                                    \
      "SLAM camera logs: at most this many unmatched features (the strongest) start new "       \
      "candidates per frame")                                                                    \
  INT(slam_cand_max_missed, 5, 1, 100000, "",                                                    \
      "SLAM camera logs: a candidate not matched in this many consecutive frames is dropped")    \
  BOOL(slam_refine, true,                                                                       \
       "SLAM camera logs: after the run, bundle-adjust the best particle's path and map over "    \
       "every pixel the filter associated and the odometry (slam_refine.h); the CLI writes "     \
       "refined.tum and map_refined.txt beside the filter's outputs")                            \
  INT(slam_refine_iterations, 30, 1, 1000, "",                                                   \
      "SLAM camera logs: Levenberg-Marquardt iterations of slam_refine, per window (a run over "  \
      "1000 frames is solved in overlapping windows; docs/refine.md)")                          \
  REAL(slam_smooth_temper, 1.0, 0.0, 1.0, "",                                                    \
       "SLAM: after the run, the cloud's smoothed estimate averages every particle's whole path "  \
       "and map, an island k weighing exp(temper * its log evidence): 1 = the filter's own "        \
       "posterior, 0 = every island alike (each an independent filter); the CLI writes "          \
       "smoothed.tum and map_smoothed.txt")

namespace monoscope {

// Bounded work: the depth hypotheses one candidate holds across the filter (slam_hyp_count,
// times slam_particles when slam_candidates = particle) and those the new candidates of one
// camera frame start with (slam_camera_new_max x slam_hyp_count) may not exceed this. A
// hypothesis takes 17 bytes (depth, weight, pruned flag) and 8 more while it is reweighed:
// 2e7 hypotheses are about 500 MB. IsValid refuses larger products, naming the parameters.
constexpr double kSlamMaxHypotheses = 2e7;

struct SlamOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_SLAM_PARAMS)

  static ParamModule paramModule();
  static SlamOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  // The ranges, the cross rules, and the hypothesis bound (kSlamMaxHypotheses).
  bool IsValid(std::string* why) const;
};

// The CHOICE parameters of SlamOptions as enums (parsed once when a filter is made or given
// new options; the per-frame path never compares strings).
struct SlamModes {
  enum class Candidates { Shared, Particle };     // slam_candidates
  enum class Association { Ids, Hungarian };      // slam_association
  enum class Proposal { FastSlam1, FastSlam2 };   // slam_proposal
  Candidates candidates = Candidates::Shared;
  Association association = Association::Ids;
  Proposal proposal = Proposal::FastSlam1;
  // Throws Error naming the parameter for a value outside its choices.
  static SlamModes from(const SlamOptions& o);
};

}  // namespace monoscope
