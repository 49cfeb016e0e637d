// Monoscope: FastSLAM (Rao-Blackwellized particle filter) with Davison's histogram-based
// landmark initialization, on bearing-only logs (MRCLAM; known ids or ids dropped) and on camera
// logs (U-SURF features, descriptor + spatial cost, Hungarian; see CAMERA LOGS below).
//
// PARTICLES. Each particle has a pose (the poses are one contiguous array, so the motion model
// propagates them in place), a log-weight, a path and a landmark map.
// * Path: a shared parent-pointer tree (SlamPathNode): each frame every particle appends one
//   node (time, pose) whose parent is its previous node; resampling copies only the pointer,
//   so particles descending from the same ancestor share the common history. Dead branches are
//   freed as soon as no particle refers to them (iteratively: no deep recursion).
// * Map: a persistent 16-ary trie keyed by landmark id (SlamMap). Nodes are immutable and
//   shared between particles; updating one landmark copies only the path from the root to its
//   leaf (log16 M nodes of 16 pointers). Resampling copies the root pointer: it never copies a
//   whole map. Per-frame cost: O(N * observations * log M).
// * Landmark: an EKF with a 3-D mean and a 3x3 covariance, and an optional descriptor. For
//   bearing-only 2-D logs (MRCLAM) the height is fixed: z = 0 and the z row/column of the
//   covariance are not updated (the bearing does not observe it).
//
// PROPOSAL. FastSLAM 1.0: MotionModel::propagate (motion.h) in steps of at most slam_step_max_s
// with the odometry read at t - slam_odom_delay_s and its FSR components scaled by
// slam_odom_scale_for / slam_odom_scale_rot (MRCLAM's odometry is the commanded velocity), plus
// a random walk slam_time_sigma_xy / slam_time_sigma_beta per square root of a second.
// FastSLAM 2.0 (slam_proposal = fastslam2; Montemerlo et al., IJCAI 2003): at an instant with
// observations of mapped landmarks, each particle's pose is drawn again from the
// measurement-informed proposal instead of keeping its motion-model sample. The prior is Gaussian:
// mean = the particle's pose at its last observation update (its "anchor") composed with the MEAN
// increment of all particles since their anchors, covariance = the covariance of those increments
// (every particle saw the same odometry, so their spread is exactly the motion noise accumulated
// since the last update, across landmark-free gaps too), rotated into each anchor's frame. The
// observations are folded in one at a time by an EKF on the pose (bearing Jacobian J_pose,
// innovation variance J_pose Sigma J_pose^T + J_point P J_point^T + sigma^2; innovations beyond
// slam_gate_chi2 do not move it), the pose is sampled from the result, and the weight is the
// product of the robust likelihoods of each innovation under that marginal variance (the
// particle's pose uncertainty integrated out). Then the landmark EKFs update from the sampled
// pose as in 1.0. Candidates and first sightings are unchanged.
//
// WEIGHTS. Each observation of a mapped landmark updates that particle's landmark EKF and adds
// to its log-weight the log of the robust likelihood
//   p(e) = (1 - slam_outlier_weight) N(e; 0, S) + slam_outlier_weight / (2 fov_half),
// e = measured - predicted bearing, S = H P H^T + slam_bearing_sigma^2. An innovation beyond
// the gate (e^2 / S > slam_gate_chi2) scores the outlier term only and does not update the EKF.
// slam_weight_bearing_sigma > 0 replaces slam_bearing_sigma in the weights only (here, in the
// FastSLAM 2.0 weight and in the per-particle candidates' predictive likelihood), as
// slam_weight_pixel_sigma does on camera logs; the EKFs, the proposal and the gates keep it.
// Resampling: low-variance (systematic) when N_eff / N < slam_resample_threshold.
// ISLANDS (slam_islands = K > 1; an island particle filter without interaction, Verge et al.,
// Statistics and Computing 2015): particles [k N / K, (k + 1) N / K) form island k, which tests
// N_eff and resamples among its own particles only; after resampling its particles share the
// island's total weight equally, so an island's weight is the filter's estimate of the data's
// marginal likelihood under it. The weights stay comparable across islands: the best particle
// (the output path and map), the weighted mean and N_eff are over all particles, and so come
// from the island the data favour (the frame's N_eff is then mostly the leading island's, at
// most about N / K once the islands' evidence differs). Why: resampling leaves one ancestor
// for the old part of the path, so a single filter commits to one early path whatever N; K
// islands keep K ancestries. The per-frame cost is that of N particles. Every island starts
// from the same pose. What is computed from the weighted mean (shared candidates, the camera
// logs' one association per frame) is then the leading island's, so islands are independent
// filters only with slam_candidates = particle (MRCLAM); on camera logs they ran but did not
// help (docs/slam.md).
// log_evidence (SlamState): the log of the estimated marginal likelihood of the data, summed
// over the weight updates: log(sum_i wbar_i p(z | particle i)), wbar the normalised weights
// before the update (with islands: of the mixture of the islands, each with prior mass 1 / K).
//
// LANDMARK INITIALIZATION (Davison, ICCV 2003). The first sighting of an id creates a
// IDS DROPPED (slam_association = hungarian; the log's ids are kept only for evaluation, in
// SlamPair::true_landmark_id). Per instant, each particle assigns the bearings to the landmarks of
// its own map that it sees (|predicted bearing| within the field of view) by solveAssignment on
// c = e^2 / S (e, S as above), pairs with c > slam_assoc_gate_chi2 forbidden, a bearing left
// unmatched costing slam_assoc_gate_chi2, a landmark left unmatched costing nothing. A matched
// bearing weighs and updates as with ids; an unmatched one adds log(slam_outlier_weight /
// (2 fov_half)) (clutter). The bearings the BEST particle leaves unmatched go to the shared
// candidates: each is given to the alive candidate with the smallest chi-square over its
// hypotheses' predicted bearings (from the weighted-mean pose) within the gate, one bearing per
// candidate, or else starts a new candidate with a fresh id (SlamState::next_id). Needs
// slam_proposal = fastslam1.
//
// CANDIDATE: slam_hyp_count depth hypotheses along the ray from the sensor at the weighted-mean
// pose, in [slam_hyp_min_depth, slam_hyp_max_depth], uniform in depth or (slam_hyp_spacing =
// inverse) uniform in inverse depth, with equal weights. The weights are likelihoods; the
// depth distribution (mean_depth_m, sigma_depth_m, the conversion test, the landmark made) puts
// the prior slam_hyp_prior on them: "depth" (default) = uniform in depth whatever the spacing
// (hypothesis k counts with the width of its cell, (d[k+1] - d[k-1]) / 2), so the spacing is
// only the discretisation; "log" = uniform in log depth (cell width over depth), the one
// prior under which a histogram's predictive likelihood does not depend on the map's scale
// within the range (uniform in depth favours a particle whose map is larger by the factor s by
// s for each landmark, uniform in inverse depth by 1 / s: docs/slam.md); "spacing" = each
// hypothesis the same mass, which with inverse spacing is a prior uniform in inverse depth,
// biased to near depths (on camera logs the map then shrank the odometry's scale:
// docs/slam.md). Each later observation of the id multiplies each surviving hypothesis' weight by the bearing likelihood N(e; 0, S) of its
// point seen from the current weighted-mean pose, S = slam_bearing_sigma^2 + J Sigma J^T
// (Sigma: the particles' pose covariance, J: d bearing / d pose), then renormalises; a
// hypothesis whose weight falls below slam_hyp_prune times the largest is pruned for good.
// When sigma_depth / mean_depth < slam_init_ratio with at least slam_init_min_hyps hypotheses
// alive, the candidate becomes a landmark: its mean and covariance (the weighted spread of the
// surviving points along the ray plus the lateral spread depth * slam_bearing_sigma) are
// expressed in the frame of the current weighted-mean pose and put into each particle's map in
// that particle's own frame, so each particle's landmark is consistent with its own pose. A
// candidate observed slam_cand_max_frames times without converging is dropped (the next
// sighting starts a new one).
// A candidate still open towards slam_hyp_max_depth (its farthest hypothesis alive) only says
// "farther than": its mean and spread are then set by the range's end, and with a weak
// parallax sigma / mean can fall below slam_init_ratio anyway (a histogram flat from 3.2 m to
// 10 m has sigma / mean = 0.297). slam_init_bounded = on refuses to convert such a histogram.
//   Candidates are SHARED by default (slam_candidates = shared): (1) cost: a histogram per
//   particle costs N * slam_hyp_count per observation; (2) what the histogram resolves is depth
//   along the ray, which the pose spread of a tracked filter hardly affects (it is accounted
//   for in S); (3) the GUI draws one histogram per candidate. The price: at conversion every
//   particle gets the same landmark relative to its pose, the pose-landmark correlation of the
//   first sightings is not represented, and a candidate's sightings never weigh the particles.
//   slam_candidates = particle (bearing logs, known ids) gives each particle its own
//   histograms instead: made along the ray from that particle's pose, reweighted from that
//   particle's pose (S = slam_bearing_sigma^2), converted into that particle's map alone, and
//   each sighting multiplies the particle's weight by the histogram's predictive likelihood
//   (1 - w) sum_k m_k w_k N(e_k; 0, S) / sum_k m_k w_k + w / (2 fov_half), m_k the prior mass
//   above. This is the Rao-Blackwellized form (a candidate is a landmark whose posterior is a
//   discrete distribution along the ray) and matters where the filter is NOT tracked: on
//   MRCLAM the robots spin for tens of seconds between sightings, the cloud's heading spreads
//   by tenths of a radian, and a re-sighting after a pure rotation measures that rotation at
//   any depth. Each particle's candidates are immutable shared nodes, replaced when updated, so
//   resampling copies pointers; cost N * slam_hyp_count per candidate sighting (MRCLAM: a few
//   sightings per second). The GUI and the frame result show the best particle's candidates.
//   Measured in docs/slam.md.
//
// ODOMETRY CORRECTION (odometry_correction = on; odometry_correction.h): each odometry step is
// corrected by the online turn-scale / drift estimate (fed with the observations' ids) before
// the motion model; the estimate then replaces slam_odom_scale_rot.
//
// DATA ASSOCIATION (bearing-only logs): known ids (the observation's landmark_id; observations
// without an id, e.g. other robots, are ignored), or ids dropped (slam_association = hungarian,
// above).
//
// CAMERA LOGS (no bearings; a camera with images, e.g. `simulate --set sim_bearings=false`).
// Per frame: U-SURF (surf_* parameters, at most slam_camera_features keypoints), then ONE
// association for the whole cloud: rows = the best particle's landmarks that project into the
// image (10% margin) from the weighted-mean pose, then the candidates whose mean-depth point
// does; columns = the features; matchFeatures (matching.h: descriptor + spatial cost, match_*
// parameters, Hungarian). A landmark row predicts its projection with the innovation covariance
// J_pose Sigma J_pose^T + J_point P J_point^T + slam_pixel_sigma^2 I (Sigma: the cloud's pose
// covariance); a candidate row predicts the projection of its mean-depth point with
// J_point (sigma_depth^2 d d^T) J_point^T + J_pose Sigma J_pose^T + slam_pixel_sigma^2 I: the
// Gaussian that covers the histogram's segment of the epipolar line. Descriptor distances are
// computed once per frame and so is the spatial term: the tracked cloud is one cluster (its
// spread is in Sigma). Cost per frame: one rows x features descriptor matrix (64 floats a pair)
// and one sparse Hungarian, independent of N; per particle only the EKF updates and weights,
// O(N * matches * log M). Then, per particle, each matched landmark: its 3-D EKF updates from
// the pixel (2-D innovation e, S = J_point P J_point^T + slam_pixel_sigma^2 I, J_point from
// projectWorldPoint at the particle's pose; no update beyond slam_gate_chi2) and the weight
// gains log((1 - w) N(e; 0, S) + w / image area), w = slam_outlier_weight; a landmark behind the
// particle's camera or outside its image scores w / area. Each matched candidate reweights its
// hypotheses (points along its 3-D ray) by N(e; 0, S) seen from the mean pose, S =
// slam_pixel_sigma^2 I + J_pose Sigma J_pose^T; it converts as above (lateral spread = depth *
// slam_pixel_sigma / fx), into every particle's map in its own frame, with its appearance (the
// first sighting's descriptor and sign, SlamState::appearance, shared). A candidate unmatched in
// slam_cand_max_missed consecutive frames, or observed slam_cand_max_frames times without
// converging, is dropped. The strongest slam_camera_new_max unmatched features start new
// candidates (rays from the mean pose's camera through the undistorted pixel). The proposal is
// FastSLAM 1.0, or with slam_proposal = fastslam2 each pose re-drawn given the matched pixels
// (slam_association does not apply to camera logs). After the run, slam_refine.h bundle-adjusts
// the best particle's path and map over the same associations (slam_refine).
//
// DETERMINISM. Every draw comes from the state's Rng (seeded from `seed`), in particle order.
// Single-threaded. Same seed, same bits.
//
// STATE. SlamState is a copyable value (pose array, weights, map roots, path nodes,
// candidates, RNG, bookkeeping); copying it is O(N + candidates * hypotheses): maps and paths
// are shared immutable nodes. SlamRunner implements SteppableFilter (session.h) with it.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/features.h"
#include "monoscope/geometry.h"
#include "monoscope/matching.h"
#include "monoscope/motion.h"
#include "monoscope/odometry_correction.h"
#include "monoscope/params.h"
#include "monoscope/rng.h"
#include "monoscope/session.h"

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
      "SLAM camera logs: Levenberg-Marquardt iterations of slam_refine")                         \
  REAL(slam_smooth_temper, 1.0, 0.0, 1.0, "",                                                    \
       "SLAM: after the run, the cloud's smoothed estimate averages every particle's whole path "  \
       "and map, an island k weighing exp(temper * its log evidence): 1 = the filter's own "        \
       "posterior, 0 = every island alike (each an independent filter); the CLI writes "          \
       "smoothed.tum and map_smoothed.txt")

namespace monoscope {

struct SlamOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_SLAM_PARAMS)

  static ParamModule paramModule();
  static SlamOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  bool IsValid(std::string* why) const;
};

// One landmark's EKF.
struct SlamLandmark {
  int id = -1;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();      // world (m); z = 0 for 2-D logs
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();   // m^2
  int observations = 0;
  std::vector<float> descriptor;                       // optional
};

// The persistent copy-on-write map: a 16-ary trie keyed by id (>= 0). A value type whose copy
// is one pointer; set() returns nothing but replaces only the nodes on one root-to-leaf path.
class SlamMap {
 public:
  static constexpr int kBits = 4;
  static constexpr int kFan = 1 << kBits;
  struct Node;
  using NodePtr = std::shared_ptr<const Node>;
  struct Node {
    std::array<NodePtr, kFan> child;               // inner nodes
    std::shared_ptr<const SlamLandmark> leaf;      // level-0 nodes
  };

  std::size_t size() const { return size_; }
  int depth() const { return depth_; }
  const SlamLandmark* find(int id) const;
  // Inserts or replaces landmark l (l.id >= 0).
  void set(const SlamLandmark& l);
  // Every landmark, by increasing id.
  void forEach(const std::function<void(const SlamLandmark&)>& f) const;
  // A map with the same content and no node shared with this one (the benchmark's naive peer).
  SlamMap deepCopy() const;
  const Node* root() const { return root_.get(); }

 private:
  NodePtr root_;
  int depth_ = 0;  // levels above the leaves; capacity 16^(depth+1)
  std::size_t size_ = 0;
};

// One node of the particles' shared path tree.
struct SlamPathNode {
  double t = 0.0;
  Pose2 pose;
  mutable std::shared_ptr<const SlamPathNode> parent;  // mutable only for iterative release
  SlamPathNode(double t_, const Pose2& p, std::shared_ptr<const SlamPathNode> par)
      : t(t_), pose(p), parent(std::move(par)) {}
  ~SlamPathNode();
};
using SlamPath = std::shared_ptr<const SlamPathNode>;
// The path ending at node, oldest first.
std::vector<TimedPose> slamPathPoses(const SlamPath& node);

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
  // Runner bookkeeping.
  double t = 0.0;
  Pose2 odom;
  std::size_t next_frame = 0;
  bool initialized = false;
  OdometryCorrectorState odo;  // odometry correction (odometry_correction.h)
};

struct SlamEstimate {
  Pose2 mean;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // (x, y, wrapPi(beta - mean))
};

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
  // histograms, and starts candidates from unmatched features. See "CAMERA LOGS" above.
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
  // FastSLAM 2.0: re-draws every pose given the observations z[j] (j in known) of mapped
  // landmarks and adds their log-likelihoods to the weights.
  // Ids dropped (slam_association = hungarian): see the top of this file.
  std::vector<SlamPair> observeUnknown(const std::vector<std::pair<double, int>>& z,
                                       const BearingSensor& s, std::vector<int>* converged);
  SlamCandidate makeCandidate(int id, double bearing, const BearingSensor& s,
                              const SlamEstimate& est) const;
  void proposeFastSlam2(const std::vector<std::pair<double, int>>& z,
                        const std::vector<std::size_t>& known, const BearingSensor& s);
  // FastSLAM 2.0 pieces: the Gaussian prior of the increments since the anchors, one
  // particle's prior pose and covariance, and drawing its pose (adding logw to its weight).
  struct Fs2Prior {
    Eigen::Vector3d mean;
    Eigen::Matrix3d C;
  };
  Fs2Prior fs2Prior();
  void fs2PriorOf(std::size_t i, const Fs2Prior& pr, Pose2* mu, Eigen::Matrix3d* Sigma) const;
  void fs2Sample(std::size_t i, Pose2 mu, const Eigen::Matrix3d& Sigma, double logw);
  // Camera logs: the same with pixel observations (landmark id, feature position).
  void proposeFastSlam2Pixels(const std::vector<std::pair<int, Eigen::Vector2d>>& z,
                              const PinholeCamera& cam, const CameraMount& mount);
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
  // Camera logs (slam_camera.cpp).
  SlamCandidate makeCandidateRay(int id, const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& dir) const;
  // Reweights c's hypotheses by the pixel likelihood; returns whether it converged.
  bool updateCandidatePixel(SlamCandidate& c, const Eigen::Vector2d& uv, const PinholeCamera& cam,
                            const CameraMount& mount, const SlamEstimate& e) const;
  void convertRay(const SlamCandidate& c, const PinholeCamera& cam, const CameraMount& mount,
                  const SlamEstimate& e);
  void setDepthHypotheses(SlamCandidate* c) const;
  // Multiplies c's alive hypotheses by exp(lw) (log-likelihoods, -inf = impossible), prunes,
  // renormalises and updates its statistics; returns whether it meets the conversion rule.
  bool reweight(SlamCandidate& c, const std::vector<double>& lw) const;
  // Prior mass of c's hypothesis k under slam_hyp_prior (1, its cell's width in depth, or that
  // width over its depth).
  double priorMass(const SlamCandidate& c, std::size_t k) const;
  // The bearing variance of the particle weights: slam_weight_bearing_sigma^2, or
  // slam_bearing_sigma^2 when that is 0.
  double weightSig2() const {
    const double w = o_.slam_weight_bearing_sigma > 0.0 ? o_.slam_weight_bearing_sigma
                                                         : o_.slam_bearing_sigma;
    return w * w;
  }
  // c's mean_depth_m and sigma_depth_m from its alive hypotheses under slam_hyp_prior.
  void depthStatistics(SlamCandidate& c) const;

  SlamOptions o_;
  std::unique_ptr<MotionModel> motion_;
  SlamState s_;
  bool deepCopy_ = false;
};

// Drives a SlamFilter over a bearing-only Dataset; implements the session's SteppableFilter.
class SlamRunner final : public SteppableFilter {
 public:
  // Throws Error when the log has no bearings or the parameters are invalid.
  SlamRunner(const Dataset& d, const ParamSet& p);

  std::string name() const override { return "fastslam"; }
  std::size_t frameCount() const override { return data_.size(); }
  double frameTime(std::size_t k) const override { return data_.frame(k).t; }
  void reset(const ParamSet& p) override;
  void setParams(const ParamSet& p) override;
  std::shared_ptr<const FrameResult> step(std::size_t k) override;
  std::shared_ptr<const FilterState> snapshot() const override;
  void restore(const FilterState& s) override;

  bool done() const { return filter_.state().next_frame >= data_.size(); }
  // Camera mode: the log has no bearings but a camera with images (see CAMERA LOGS above).
  bool cameraMode() const { return static_cast<bool>(extractor_); }
  // Processes the next frame.
  SlamFrameResult stepNext();
  const SlamFilter& filter() const { return filter_; }
  // Particle i's map as a frame result gives it (SlamFrameResult::map for the best particle):
  // its landmarks in id order, without those a camera log has deleted.
  std::vector<SlamLandmark> mapOf(std::size_t i) const;
  // Benchmark peer: resampling deep-copies every map (SlamFilter::setDeepCopyOnResample).
  void setDeepCopyOnResample(bool on) { filter_.setDeepCopyOnResample(on); }

 private:
  bool deletedLandmark(int id) const;
  Pose2 odometryAt(double t) const;
  void propagateTo(double t);
  void observeImage(std::size_t k, SlamFrameResult& res);

  const Dataset& data_;
  SlamOptions o_;
  SlamFilter filter_;
  BearingSensor sensor_;
  std::vector<double> frameT_;
  std::vector<Pose2> frameOdom_;
  OdometryCorrector corrector_;
  // Camera mode.
  std::shared_ptr<const FeatureExtractor> extractor_;
  PinholeCamera camera_;
  CameraMount mount_;
  MatchOptions match_;
  ParamSet params_;  // for slam_refine at the last frame
};

// A whole run, for the CLI, tests and docs.
struct SlamRunSummary {
  std::vector<TimedPose> mean_track;   // weighted mean per frame
  std::vector<TimedPose> best_path;    // the final best particle's path
  std::vector<SlamLandmark> map;       // the final best particle's map
  std::shared_ptr<const SlamRefineSummary> refined;  // the last frame's (slam_refine), or null
  std::shared_ptr<const SlamSmoothed> smoothed;      // the last frame's (slam_smooth_temper)
  std::size_t frames = 0;
};
SlamRunSummary runSlam(SlamRunner& r, const std::function<void(const SlamFrameResult&)>& each = {});

// Landmark errors of an estimated map against the true one, after the SE(2) transform
// (rotation, translation) est -> truth; ids matched. Returns per-landmark errors (m).
std::vector<double> landmarkErrors(const std::vector<SlamLandmark>& est, const LandmarkMap& truth,
                                   double rotation_rad, const Eigen::Vector2d& translation_m);
// The same without ids (ids dropped): each estimated landmark's distance to the nearest true one.
std::vector<double> landmarkErrorsNearest(const std::vector<SlamLandmark>& est,
                                          const LandmarkMap& truth, double rotation_rad,
                                          const Eigen::Vector2d& translation_m);

// Camera logs: the reference position of each landmark, triangulated from the features it was
// matched with (every SlamPair of the run, the first sighting included) seen from the GROUND-
// TRUTH poses: the least-squares intersection of the rays (undistorted, through the mount);
// observations reprojecting more than max_reproj_px from that point are dropped and it is
// triangulated again. Kept when at least min_obs observations remain and their rays span at
// least min_parallax_rad. What the filter should have found given its own associations.
class SlamFeatureTracks {
 public:
  // Adds the pairs of one frame seen from the true pose.
  void add(const Pose2& truth, const std::vector<SlamPair>& pairs);
  std::vector<SlamLandmark> triangulate(const PinholeCamera& cam, const CameraMount& mount,
                                        int min_obs = 3, double min_parallax_rad = 0.05,
                                        double max_reproj_px = 3.0) const;
  // With the scene known (the simulator): each observation's ray from the true pose is cast
  // into it (cast returns false when it hits nothing); the reference is the per-axis median of
  // the hits of a track with at least min_hits of them. Exact up to the feature's image noise.
  using CastFn = std::function<bool(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                    Eigen::Vector3d* hit)>;
  std::vector<SlamLandmark> castToScene(const PinholeCamera& cam, const CameraMount& mount,
                                        const CastFn& cast, int min_hits = 2) const;

 private:
  struct Obs {
    Pose2 pose;
    Eigen::Vector2d uv;
  };
  std::vector<std::vector<Obs>> byId_;
};

// 3-D landmark errors against references (ids matched) after the SE(2) transform est -> truth
// (rotation about z, translation in x and y; z unchanged).
std::vector<double> landmarkErrors3d(const std::vector<SlamLandmark>& est,
                                     const std::vector<SlamLandmark>& reference,
                                     double rotation_rad, const Eigen::Vector2d& translation_m);

}  // namespace monoscope
