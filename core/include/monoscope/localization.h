// Monoscope: Monte Carlo localization (MCL) in a known landmark map, on bearing-only logs
// (MRCLAM) and camera logs (SURF features matched to the map's descriptors).
//
//   ParamSet p = ...;                     // mcl_* parameters, the motion alphas, seed
//   MclLocalizer loc(dataset, p, false);  // true: global (start unknown); throws Error
//   MclRunSummary s = runLocalization(loc);   // or: while (!loc.done()) loc.step();
//
// MclFilter is the particle filter proper (motion, bearing and pixel updates, low-variance
// resampling, optional KLD-sampling and augmented-MCL injection); MclLocalizer drives it over
// a log (OdometryFeed) and associates the observations (mcl_association, or matchFeatures on
// camera logs). MclState is a copyable value: restoring a snapshot and stepping again gives
// the same bits, whatever mcl_threads is. The model and the measured figures are in
// docs/localization.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/estimation.h"
#include "monoscope/features.h"
#include "monoscope/geometry.h"
#include "monoscope/matching.h"
#include "monoscope/motion.h"
#include "monoscope/odometry_correction.h"
#include "monoscope/odometry_feed.h"
#include "monoscope/params.h"
#include "monoscope/rng.h"

#define MONOSCOPE_MCL_PARAMS(REAL, INT, BOOL, CHOICE)                                          \
  INT(mcl_particles, 2000, 1, 2000000, "",                                                    \
      "MCL: number of particles (the maximum when KLD-sampling is on)")                       \
  INT(mcl_threads, 1, 1, 64, "",                                                           \
      "MCL: worker threads for the motion and observation updates (results do not depend on it)") \
  REAL(mcl_bearing_sigma, 0.03, 1e-5, 3.0, "rad",                                              \
       "MCL: standard deviation of a bearing error (bearing-only logs)")                       \
  REAL(mcl_pixel_sigma, 2.0, 0.01, 1000.0, "px",                                               \
       "MCL: standard deviation of an image-position error per axis (camera logs)")            \
  REAL(mcl_outlier_weight, 0.05, 0.0, 0.999, "",                                               \
       "MCL: weight of the uniform outlier term mixed with the Gaussian likelihood")           \
  REAL(mcl_resample_threshold, 0.5, 0.0, 1.0, "",                                              \
       "MCL: resample (low-variance) when N_eff / N falls below this")                         \
  BOOL(mcl_kld, false, "MCL: adapt the particle count by KLD-sampling at each resampling")     \
  REAL(mcl_kld_epsilon, 0.05, 1e-4, 1.0, "", "MCL KLD: bound on the Kullback-Leibler error")   \
  REAL(mcl_kld_z, 2.326, 0.0, 10.0, "",                                                        \
       "MCL KLD: upper standard-normal quantile of the confidence (2.326 = 99%)")             \
  REAL(mcl_kld_bin_xy, 0.2, 0.001, 100.0, "m", "MCL KLD: histogram bin size in x and y")       \
  REAL(mcl_kld_bin_beta, 0.1745, 0.001, 6.2832, "rad", "MCL KLD: histogram bin size in beta")  \
  INT(mcl_kld_min_particles, 500, 1, 2000000, "", "MCL KLD: smallest particle count")          \
  REAL(mcl_alpha_slow, 0.0, 0.0, 1.0, "",                                                      \
       "MCL augmented: update rate of the long-term likelihood average (0 = no injection)")    \
  REAL(mcl_alpha_fast, 0.1, 0.0, 1.0, "",                                                      \
       "MCL augmented: update rate of the short-term likelihood average")                      \
  REAL(mcl_inject_max, 0.25, 0.0, 1.0, "",                                                     \
       "MCL augmented: largest fraction of particles replaced by random ones at a resampling") \
  CHOICE(mcl_inject_mode, "observation", "observation|uniform",                                \
         "MCL augmented: random particles from the frame's observations (sensor resetting) "   \
         "or uniform over the map bounds")                                                     \
  REAL(mcl_inject_range_min, 0.3, 0.0, 100.0, "m",                                             \
       "MCL observation injection: smallest distance to the observed landmark")                \
  REAL(mcl_inject_range_max, 6.0, 0.01, 100.0, "m",                                            \
       "MCL observation injection: largest distance to the observed landmark")                 \
  REAL(mcl_init_sigma_xy, 0.05, 0.0, 100.0, "m",                                               \
       "MCL tracking: standard deviation of the initial particles around the start, x and y")  \
  REAL(mcl_init_sigma_beta, 0.05, 0.0, 10.0, "rad",                                            \
       "MCL tracking: standard deviation of the initial heading")                              \
  REAL(mcl_global_margin_m, 1.5, 0.0, 1000.0, "m",                                             \
       "MCL global: the map's landmark bounds grown by this give the initial particle region") \
  CHOICE(mcl_association, "ids", "ids|hungarian",                                              \
         "MCL bearing association: ids = the log's landmark ids; hungarian = ids dropped, "     \
         "assignment on the bearing innovation cost")                                          \
  REAL(mcl_assoc_gate_chi2, 9.0, 0.01, 1e6, "chi2 (1 dof)",                                    \
       "MCL association: gate on the squared normalised bearing innovation; also the cost of " \
       "leaving an observation unmatched")                                                     \
  REAL(mcl_odom_delay_s, 0.0, -2.0, 2.0, "s",                                                  \
       "MCL: the motion at time t is the odometry's at t minus this (commanded velocities "    \
       "lead the executed motion)")                                                            \
  REAL(mcl_odom_scale_for, 1.0, 0.01, 10.0, "",                                                \
       "MCL: factor on the odometry's forward and sideward translation")                      \
  REAL(mcl_odom_scale_rot, 1.0, 0.01, 10.0, "", "MCL: factor on the odometry's rotation")      \
  REAL(mcl_step_max_s, 0.25, 0.001, 100.0, "s",                                                \
       "MCL: longest motion step; longer intervals are propagated in several steps")           \
  REAL(mcl_time_sigma_xy, 0.0, 0.0, 10.0, "m/sqrt(s)",                                         \
       "MCL: random-walk position noise per square root of a second, on top of the motion "    \
       "model")                                                                                \
  REAL(mcl_time_sigma_beta, 0.0, 0.0, 10.0, "rad/sqrt(s)",                                     \
       "MCL: random-walk heading noise per square root of a second")                           \
  INT(mcl_camera_features, 300, 0, 1000000, "",                                                 \
      "MCL camera logs: the strongest this many SURF keypoints per frame are matched (0 = all; " \
      "a smaller surf_max_keypoints wins)")

namespace monoscope {

struct MclOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_MCL_PARAMS)

  static ParamModule paramModule();
  static MclOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  bool IsValid(std::string* why) const;
};

// The CHOICE parameters of MclOptions as enums, parsed once when a localizer is made (the
// per-frame path never compares strings).
struct MclModes {
  enum class Association { Ids, Hungarian };  // mcl_association
  enum class Inject { Observation, Uniform };  // mcl_inject_mode
  Association association = Association::Ids;
  Inject inject = Inject::Observation;

  // Throws Error naming the parameter for a choice it does not know.
  static MclModes from(const MclOptions& o);
};

// Particles per chunk: the unit of work of a thread and of a random sub-stream.
constexpr std::size_t kMclChunk = 4096;

// Axis-aligned region of the plane (m).
struct MclBounds {
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
};
// The bounds of a map's landmarks grown by margin_m. Throws Error for an empty map.
MclBounds mapBounds(const LandmarkMap& map, double margin_m);

// The filter's whole state: a copyable value.
struct MclState {
  std::vector<Pose2> particles;  // contiguous poses (the motion model's array)
  std::vector<double> logw;      // log-weights, same length; max is 0 after normalisation
  Rng rng{42};
  double w_slow = 0.0, w_fast = 0.0;  // likelihood averages (augmented MCL); 0 = not yet set
  std::uint64_t steps = 0;            // updates done (diagnostics)
  // Localizer bookkeeping (unused by a bare MclFilter):
  double t = 0.0;               // time the particles are at
  Pose2 odom;                   // odometry pose at t - mcl_odom_delay_s
  std::size_t next_frame = 0;   // the frame the localizer processes next
  bool initialized = false;
  OdometryCorrectorState odo;   // odometry correction (odometry_correction.h)
};

// One bearing observation matched to a landmark (the input of the bearing update).
struct MclBearing {
  double bearing_rad = 0.0;
  Eigen::Vector2d landmark = Eigen::Vector2d::Zero();  // world (m)
};
// One image observation matched to a 3-D landmark.
struct MclPixel {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();        // px
  Eigen::Vector3d landmark = Eigen::Vector3d::Zero();  // world (m)
};

// The weighted mean and covariance of the particles (beta: circular mean; covariance of
// (x, y, wrapPi(beta - mean))).
using MclEstimate = PoseEstimate;  // estimation.h

// One observation -> landmark pair of a frame, for the GUI and the evaluation.
struct MclPair {
  int observation = -1;       // index in the frame's observation list
  int landmark_id = -1;       // the map id it was matched to
  // Bearings: the log's id (barcode truth), -1 when none (clutter). Camera logs: landmark_id
  // when the frame has ground truth and the landmark projects from it within kMclTruePairPx of
  // the feature (a geometrically correct pair), else -1.
  int true_landmark_id = -1;
  double measured = 0.0;      // rad (bearing) or, for pixels, u
  double predicted = 0.0;     // from the estimate's mean (rad, or u)
  double cost = 0.0;          // association cost (0 for ids)
  double likelihood = 0.0;    // weighted mean over the particles of p(z | x)
};

// A camera pair is correct when its landmark projects within this of the feature (px) from the
// ground-truth pose.
constexpr double kMclTruePairPx = 3.0;

struct MclTiming {
  double predict_ms = 0, associate_ms = 0, update_ms = 0, resample_ms = 0, total_ms = 0;
  double extract_ms = 0;  // camera logs: feature extraction (inside total, not in the others)
};

// What one frame did, for the GUI and the CLI. The particle copies are filled only when asked
// (MclLocalizer::setKeepParticles), since at 10^5 particles they cost more than the update.
struct MclFrameResult {
  std::size_t frame = 0;
  double t = 0.0;  // the time of the estimate (s)
  std::vector<Pose2> particles_before;  // after the observation update, before resampling
  std::vector<double> weights_before;   // normalised, same length
  std::vector<Pose2> particles_after;   // after resampling (and injection)
  std::vector<double> weights_after;
  std::size_t particle_count = 0;  // after resampling
  double n_eff = 0.0;              // before resampling
  double n_eff_ratio = 0.0;        // n_eff / N
  bool updated = false;            // at least one observation was used
  bool resampled = false;
  int injected = 0;                // random particles injected at this resampling
  double w_slow = 0.0, w_fast = 0.0;
  std::vector<MclPair> pairs;
  int observations = 0;            // observations in the frame
  MclEstimate estimate;
  std::optional<Pose2> ground_truth;
  MclTiming timing;
  // The odometry correction's estimate after this frame (enabled = odometry_correction on).
  OdometryCorrectionResult odometry_correction;
  // Camera logs only (all empty for bearing-only logs): the frame's features and the matcher's
  // full result, for the image and assignment views. match.cost is rows = candidate landmarks
  // x columns = keypoints; match_input keeps the predictions (predicted_px, innovation_cov_px2)
  // and the feature positions the matcher saw.
  std::vector<cv::KeyPoint> keypoints;  // the frame's features (SURF), image px
  MatchInput match_input;               // without the descriptors (empty Mats), to stay small
  MatchResult match;
  std::vector<int> match_landmark_ids;  // row -> map landmark id
};

// The particle filter proper, independent of any log.
class MclFilter {
 public:
  MclFilter(const MclOptions& o, const MotionOptions& m, std::uint64_t seed);

  const MclOptions& options() const { return o_; }
  MclState& state() { return s_; }
  const MclState& state() const { return s_; }
  std::size_t size() const { return s_.particles.size(); }

  // Gaussian cloud around `start`, mcl_particles particles.
  void initTracking(const Pose2& start);
  // Uniform over `b`, headings uniform.
  void initGlobal(const MclBounds& b);

  // Moves the particles by the odometry step (already delayed and scaled by the caller, or
  // not), then adds the time random walk for dt_s.
  void predict(const Pose2& odomPrev, const Pose2& odomCur, double dt_s);

  // Observation updates; return the per-observation weighted mean likelihood (for the pairs)
  // and accumulate the frame's log-likelihood average for augmented MCL.
  std::vector<double> updateBearings(const std::vector<MclBearing>& z, const BearingSensor& s);
  std::vector<double> updatePixels(const std::vector<MclPixel>& z, const PinholeCamera& cam,
                                   const CameraMount& mount);

  double nEff() const;
  std::vector<double> normalizedWeights() const;
  MclEstimate estimate() const;

  // Ends a frame: updates w_slow / w_fast from the frame's updates, resamples when N_eff/N is
  // below the threshold (or injection is due), injects random particles. `inject` draws one
  // random pose (nullptr: uniform over `bounds`). Returns whether it resampled; *injected.
  bool finishFrame(const MclBounds& bounds, const std::function<bool(Rng&, Pose2*)>& inject,
                   int* injected);

 private:
  void normalize();
  template <class F>
  void forChunks(std::size_t n, F&& f) const;  // f(chunk, begin, end), threads

  MclOptions o_;
  std::unique_ptr<MotionModel> motion_;
  MclState s_;
  double frameLogLikSum_ = 0.0;  // sum over the frame's observations of log mean likelihood
  int frameObs_ = 0;
  std::vector<double> scratch_;
  std::vector<Pose2> scratchPoses_;
};

// Camera logs: the frame's features (image positions, descriptor rows, optional Laplacian
// signs) matched against the map's landmarks with matchFeatures (descriptor + spatial cost,
// Hungarian). Each landmark's predicted projection is taken from the filter's weighted mean
// pose; its 2x2 covariance is J_pose * cov * J_pose^T + mcl_pixel_sigma^2 I (J_pose from
// projectWorldPoint). Landmarks without a descriptor, behind the camera or projecting outside
// the image (by more than 10% of its size) are not candidates. Returns the matched pixels in
// feature order and, in *pairs, the (feature, landmark id) pairs; *match gets the matcher's
// full result (rows = the candidate landmarks, in map order) when non-null.
struct MclMatchDetail {
  MatchInput input;               // what the matcher saw, without the descriptors (empty Mats)
  MatchResult match;              // rows = candidate landmarks, columns = features
  std::vector<int> landmark_ids;  // row -> map landmark id
};
struct MclFeatures {
  std::vector<Eigen::Vector2d> uv;  // px
  cv::Mat descriptors;              // one CV_32F row per feature
  std::vector<int> signs;           // empty = unknown
};
std::vector<MclPixel> associateFeatures(const MclFilter& f, const MclFeatures& z,
                                        const LandmarkMap& map, const PinholeCamera& cam,
                                        const CameraMount& mount, const MatchOptions& mo,
                                        std::vector<MclPair>* pairs,
                                        MclMatchDetail* detail = nullptr);

// Drives an MclFilter over a Dataset, one frame per step().
class MclLocalizer {
 public:
  // global = start unknown (uniform over the map bounds), else the first frame's ground truth
  // (or its odometry pose when the log has none). Throws Error when the log has no landmark
  // map, or neither bearings nor (camera mode) a camera, images and a map with descriptors of
  // a known type, or the parameters are invalid.
  MclLocalizer(const Dataset& d, const ParamSet& p, bool global);

  bool done() const { return filter_.state().next_frame >= data_.size(); }
  std::size_t nextFrame() const { return filter_.state().next_frame; }
  // Processes frame nextFrame(). Throws Error when done().
  MclFrameResult step();

  // Snapshot / restore: a copy of the whole state; restoring it and stepping again gives the
  // same results bit for bit.
  const MclState& state() const { return filter_.state(); }
  void setState(const MclState& s) { filter_.state() = s; }

  void setKeepParticles(bool on) { keepParticles_ = on; }
  const MclFilter& filter() const { return filter_; }
  const MclBounds& bounds() const { return bounds_; }
  bool global() const { return global_; }
  bool cameraMode() const { return static_cast<bool>(extractor_); }

 private:
  Pose2 odometryAt(double t) const { return feed_.at(t); }  // delayed by mcl_odom_delay_s
  void propagateTo(double t);
  // The frame's observation updates (after which the particles are at the frame's time).
  void observeBearings(const Frame& f, MclFrameResult& res, std::vector<MclBearing>& injectFrom);
  void observeImage(std::size_t k, MclFrameResult& res);

  const Dataset& data_;
  MclOptions o_;
  MatchOptions match_;
  MclFilter filter_;
  MclModes modes_;  // o_'s choices, parsed once
  LandmarkMap map_;
  BearingSensor sensor_;
  PinholeCamera camera_;
  CameraMount mount_;
  std::shared_ptr<const FeatureExtractor> extractor_;  // camera mode only
  MclBounds bounds_;
  bool global_ = false;
  bool keepParticles_ = false;
  OdometryFeed feed_;
  OdometryCorrector corrector_;
};

// A synthetic bearing-only log (MemoryDataset) for the demo, tests and benchmarks: a robot
// driving laps of a rounded rectangle in an 8 m x 6 m room with `landmarks` landmarks on its
// walls, odometry with a bias (3% long, 0.03 rad per metre of turn drift) and noise (FSR
// components: 5% of the forward step, 5% of the rotation, 0.02 rad per metre), bearings of the landmarks in a +-0.6 rad field of view at rate_hz with
// sigma_rad noise and, when clutter > 0, that many spurious bearings per frame with
// landmark_id = -1. With kidnap_t_s > 0 the robot is teleported at that time: from then on
// its true path is the planned one turned by kidnap_dbeta about the room's centre, while the
// odometry goes on as if nothing happened. Everything is drawn from Rng(seed).
struct SyntheticLogOptions {
  double duration_s = 120.0;
  double rate_hz = 5.0;
  int landmarks = 12;
  double sigma_rad = 0.01;
  int clutter = 0;
  double kidnap_t_s = -1.0;
  double kidnap_dbeta = 1.5707963267948966;
  std::uint64_t seed = 7;
};
std::unique_ptr<MemoryDataset> makeSyntheticBearingLog(const SyntheticLogOptions& o);

// ---- evaluation helpers (docs/localization.md) ----

struct MclRunSummary {
  std::vector<double> t;            // per frame
  std::vector<Pose2> estimate;      // per frame
  std::vector<double> error_m;      // per frame, NaN where no ground truth
  std::vector<double> n_eff_ratio;
  std::vector<double> total_ms;
  long associations = 0;            // pairs made
  long associations_correct = 0;    // pairs whose landmark equals the log's id
  double rmse_m = 0.0;              // over the frames with ground truth
  std::size_t frames = 0;           // frames processed by this call
  bool stopped = false;             // the callback ended the run before the log's end
};

// Runs a localizer from its next frame to the end of the log. `each` sees every frame's result
// and may end the run after it (RunControl::Stop, e.g. on a signal, at a frame boundary):
// the summary then holds the frames done and says it stopped.
MclRunSummary runLocalization(MclLocalizer& loc,
                              const std::function<RunControl(const MclFrameResult&)>& each = {});

// Position RMSE over frames [from, end) that have ground truth.
double rmseFrom(const MclRunSummary& s, std::size_t from);
// Lock-on: the first frame index from which the error stays below thresh_m for hold_s of log
// time (and the log goes on that long); -1 if never.
long lockOnFrame(const MclRunSummary& s, double thresh_m, double hold_s);

}  // namespace monoscope
