// Odometry correction: estimates the odometry's rotation bias online from bearing
// observations, and corrects the odometry steps a filter's motion model is fed. The model
// (OdometryErrorModel): rot_odom = s * rot_true + d * |forward|, the turn scale s and the drift
// d per metre travelled (rad/m), the translation as measured.
//
//   OdometryCorrector c(OdometryCorrectionOptions::fromParams(p), sensor);  // map mode: + map
//   OdometryCorrectorState st = c.initialState();     // a value: part of the filter's state
//   c.add(st, t, odometryPose, sightings);             // each observation instant
//   c.endFrame(st, t, odometryPose);                   // each frame; solves when due
//   Pose2 target = odometryTarget(prev, cur, &st.applied, scale_for, scale_rot);  // corrected
//   // or over a whole log without a filter: runOdometryCorrection(dataset, options)
//
// Each solve fits (s, d) to the bearings of a sliding window of odometry_window_s: map-free
// (the window's landmarks triangulated, the default; MCL and SLAM) or, with odometry_mode map
// (MCL), against the known map with the window's start pose estimated too. Huber loss, a prior
// carrying the past windows, a Levenberg-Marquardt solve (levenberg_marquardt.h). No
// randomness. The objective, the solver, how MCL and SLAM apply it, and the measured figures:
// docs/odometry.md.
#pragma once

#include <array>
#include <cstddef>
#include <deque>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/geometry.h"
#include "monoscope/motion.h"
#include "monoscope/odometry.h"
#include "monoscope/params.h"

#define MONOSCOPE_ODOMETRY_PARAMS(REAL, INT, BOOL, CHOICE)                                     \
  BOOL(odometry_correction, false,                                                              \
       "Odometry correction: estimate the turn scale and drift from the bearings and correct " \
       "the odometry before the motion model (localize and slam; on|off)")                     \
  CHOICE(odometry_mode, "map-free", "map-free|map",                                           \
         "Odometry correction: objective: map-free = landmarks triangulated in the window "     \
         "(localize and slam); map = bearings of the known map's landmarks from the window's "  \
         "poses, its start pose estimated too (localize only)")                                 \
  BOOL(odometry_pose_prior, true,                                                               \
       "Odometry correction, map mode: the filter's pose estimate and covariance at the "      \
       "window's start are a prior on its start pose (off: free, carried from the last solve)") \
  REAL(odometry_window_s, 20.0, 1.0, 3600.0, "s",                                               \
       "Odometry correction: length of the sliding window of observations, log time")          \
  INT(odometry_min_sightings, 3, 2, 100000, "",                                                 \
      "Odometry correction: sightings of a landmark in the window for it to be triangulated")  \
  REAL(odometry_min_parallax_rad, 0.05, 0.0, 3.0, "rad",                                        \
       "Odometry correction: smallest spread of a landmark's bearing rays for it to be used")  \
  INT(odometry_min_landmarks, 3, 1, 100000, "",                                                 \
      "Odometry correction: usable landmarks in the window before the estimate is updated")   \
  INT(odometry_update_every, 1, 1, 100000, "",                                                  \
      "Odometry correction: frames between two solves")                                       \
  INT(odometry_max_iterations, 5, 1, 1000, "",                                                  \
      "Odometry correction: largest number of accepted Gauss-Newton steps per solve")          \
  REAL(odometry_tolerance, 1e-6, 0.0, 1.0, "",                                                  \
       "Odometry correction: a solve stops when a step changes s and d (rad/m) by less")       \
  REAL(odometry_huber_rad, 0.02, 1e-5, 3.0, "rad",                                              \
       "Odometry correction: Huber threshold on a bearing residual")                           \
  REAL(odometry_commit_max_sigma, 0.01, 0.0, 1.0, "",                                         \
       "Odometry correction: the estimate corrects the odometry only from the first commit at " \
       "which the turn scale's standard error (bearings and the motion model's heading noise) " \
       "is at most this (0 = from the first commit)")                                          \
  REAL(odometry_memory, 1.0, 0.0, 1.0, "",                                                      \
       "Odometry correction: factor on the accumulated information at each commit (1 = keep "  \
       "all past windows, 0 = the window alone)")                                              \
  BOOL(odometry_estimate_drift, true,                                                           \
       "Odometry correction: estimate the drift per metre too (off: it stays at its initial "  \
       "value and only the turn scale is estimated)")                                          \
  REAL(odometry_init_turn_scale, 1.0, 0.5, 2.0, "",                                             \
       "Odometry correction: initial turn scale s (odometry rotation = s x true rotation)")    \
  REAL(odometry_init_drift_rad_per_m, 0.0, -0.5, 0.5, "rad/m",                                  \
       "Odometry correction: initial rotational drift per metre travelled")                   \
  REAL(odometry_lost_rad, 0.2, 0.001, 3.1416, "rad",                                             \
       "Odometry correction, map mode: when the median bearing residual after a solve exceeds " \
       "it, the window's pose is dropped (no update) until the filter hands a new one")

namespace monoscope {

struct OdometryCorrectionOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_ODOMETRY_PARAMS)

  static ParamModule paramModule();
  static OdometryCorrectionOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  bool IsValid(std::string* why) const;
};

// The odometry error model: rot_odom = turn_scale * rot_true + drift_rad_per_m * |forward|.
struct OdometryErrorModel {
  static constexpr int kSize = 2;
  using Vector = Eigen::Matrix<double, kSize, 1>;
  static const std::array<const char*, kSize> kNames;  // "turn_scale", "drift_rad_per_m"

  double turn_scale = 1.0;
  double drift_rad_per_m = 0.0;

  Vector vector() const { return Vector(turn_scale, drift_rad_per_m); }
  static OdometryErrorModel fromVector(const Vector& v) { return {v(0), v(1)}; }

  // The true step from a measured one, and the measured step from a true one (the bias).
  FsrStep correct(const FsrStep& measured) const;
  FsrStep bias(const FsrStep& truth) const;
  // The pose reached from `from` by the corrected step odomPrev -> odomCur.
  Pose2 apply(const Pose2& from, const Pose2& odomPrev, const Pose2& odomCur) const;
};

// Corrects a whole odometry track: poses[0] is kept, each later step corrected.
std::vector<Pose2> correctTrack(const std::vector<Pose2>& odometry, const OdometryErrorModel& m);

// One sighting: a landmark id and its bearing (rad, BearingSensor's convention).
struct OdometrySighting {
  int id = -1;
  double bearing_rad = 0.0;
};

// One window entry: an observation time, the raw odometry pose then, what was seen.
struct OdometryWindowEntry {
  double t = 0.0;
  Pose2 odom;
  std::vector<OdometrySighting> sightings;
  // Map mode: the filter's pose estimate at this entry and its covariance (x, y, beta), when
  // it handed them (anchor() with a covariance).
  bool has_pose = false;
  Pose2 pose;
  Eigen::Matrix3d pose_cov = Eigen::Matrix3d::Zero();
};

// The corrector's whole state: a copyable value (part of MclState / SlamState).
struct OdometryCorrectorState {
  OdometryErrorModel model;    // the current estimate
  OdometryErrorModel applied;  // what corrects the odometry: the initial values until
                               // `supported` (endFrame's commit rule), then the estimate
  std::deque<OdometryWindowEntry> window;
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();  // J^T W J of the last solve (window only)
  OdometryErrorModel::Vector prior_model = OdometryErrorModel::Vector(1.0, 0.0);  // theta_p
  Eigen::Matrix2d prior_info = Eigen::Matrix2d::Zero();                           // H_p
  double last_commit_t = 0.0;  // log time of the last commit (or of the first frame)
  bool started = false;        // a frame has been seen
  bool committed = false;      // a window has been committed
  double objective = 0.0;     // F at the estimate after the last solve (rad^2)
  // Standard error of the turn scale after the last solve: the bearings' part (the residual
  // variance times the inverse information of the window and the prior) and the odometry's
  // heading noise over the turns of the committed windows and this one (setHeadingNoise;
  // odo_info), in quadrature. +inf before a usable solve, or without turns.
  double turn_scale_sigma = std::numeric_limits<double>::infinity();
  double odo_info = 0.0;      // committed windows' turns against the heading noise (1 / s^2)
  bool supported = false;     // a commit has met the rule: the estimate corrects the odometry
  int commits = 0;            // windows committed
  int withheld = 0;           // commits before `supported` (the estimate not yet applied)
  int used_sightings = 0;     // sightings in the last solve's objective
  int used_landmarks = 0;     // landmarks triangulated in the last solve
  int iterations = 0;         // accepted steps in the last solve
  std::size_t frames = 0;     // frames seen (for odometry_update_every)
  bool solved = false;        // at least one solve so far
  // Map mode: the map pose of the window's first entry (estimated with s and d at each solve,
  // carried along the corrected odometry as the window slides), and whether there is one.
  bool anchored = false;
  Pose2 anchor;
  int lost = 0;               // map mode: times the pose was dropped (odometry_lost_rad)
};

// What the per-frame results carry.
struct OdometryCorrectionResult {
  bool enabled = false;
  double turn_scale = 1.0;
  double drift_rad_per_m = 0.0;
  double objective = 0.0;
  int window_sightings = 0;
  int window_landmarks = 0;
  int iterations = 0;
  double turn_scale_sigma = std::numeric_limits<double>::infinity();  // see the state
  bool applied = false;       // the estimate corrects the odometry (the commit rule was met)
  int withheld = 0;           // commits so far before the rule was met
};

// Appends ("odo_turn_scale", s), ("odo_drift_rad_per_m", d), ("odo_objective", F) to a frame's
// metrics (session.h) when r.enabled; nothing otherwise. The GUI plots them by these names.
void appendOdometryMetrics(const OdometryCorrectionResult& r,
                           std::vector<std::pair<std::string, double>>* metrics);

// The window's objective for one parameter vector (for tests and the GUI).
struct OdometryObjective {
  double value = 0.0;         // sum of huber(r) (rad^2), without the prior
  int sightings = 0;
  int landmarks = 0;
  std::vector<double> residuals_rad;
};

class OdometryCorrector {
 public:
  // Throws Error naming the parameter and its rule when the options are invalid, or when
  // odometry_mode is map and there is no map (map == nullptr or empty; slam). map: the known
  // landmarks (map mode; copied); translation_scale: the factor the filter applies to the
  // odometry's translation (mcl_odom_scale_for), used when integrating the window in map mode
  // (the map-free objective does not depend on it).
  OdometryCorrector(const OdometryCorrectionOptions& o, const BearingSensor& sensor,
                    const LandmarkMap* map = nullptr, double translation_scale = 1.0);

  // The odometry's heading noise as the filter's motion model states it: a standard deviation
  // of per_rad_turned x |rotation| + per_m x |forward| per step (FSR: alpha_rot and
  // alpha_rot_for; see odometryHeadingNoise). It enters the commit rule: a window whose turns
  // are small against that noise cannot tell the turn scale (endFrame). Default 0 (none).
  void setHeadingNoise(double per_rad_turned, double per_m);

  const OdometryCorrectionOptions& options() const { return o_; }
  bool enabled() const { return o_.odometry_correction; }
  // The objective in use: the known map (odometry_mode map) or map-free.
  bool mapMode() const { return mapMode_; }
  // Map mode: hands the corrector the filter's pose estimate at the window's last entry and
  // its covariance (cov; nullptr or zero: none). With a covariance they are kept with the
  // entry: a solve starts its window at the first entry that has them and takes them as a
  // Gaussian prior on the window's start pose. When the corrector has no pose (at the start, or
  // after it was dropped as lost) the window restarts at that entry, with `pose` as its start
  // pose. Ignored in map-free mode.
  void anchor(OdometryCorrectorState& s, const Pose2& pose,
              const Eigen::Matrix3d* cov = nullptr) const;
  // The state before any frame: the initial estimate, an empty window.
  OdometryCorrectorState initialState() const;

  // Adds the sightings of one instant with the raw odometry pose at that instant; drops
  // entries older than the window. Sightings with id < 0 are ignored.
  void add(OdometryCorrectorState& s, double t, const Pose2& odom,
           const std::vector<OdometrySighting>& z) const;
  // Ends a frame: adds the frame's odometry pose (so the path between observations is
  // integrated) and solves when due. Returns whether it solved. Every window of log time the
  // solve is committed (it becomes the prior). Rule: the estimate corrects the odometry only
  // from the first commit at which its turn scale's standard error (turn_scale_sigma) is at
  // most odometry_commit_max_sigma (`supported`); until then the initial values do (s = 1,
  // d = 0 by default: no correction). On a straight path the
  // turn scale is not observable and is never applied; against large odometry noise it is
  // applied only once enough turns have been seen.
  bool endFrame(OdometryCorrectorState& s, double t, const Pose2& odom) const;
  // One solve from the current estimate (the stopping rule at the top).
  void solve(OdometryCorrectorState& s) const;

  // The window's objective at model m (the landmark selection made at m itself).
  OdometryObjective objective(const std::deque<OdometryWindowEntry>& window,
                              const OdometryErrorModel& m) const;
  // Map mode: the window's objective at model m with the window's first entry at map pose
  // start (residuals of the sightings of landmarks in the map). Throws Error without a map.
  OdometryObjective mapObjective(const std::deque<OdometryWindowEntry>& window,
                                 const Pose2& start, const OdometryErrorModel& m) const;

  static OdometryCorrectionResult result(const OdometryCorrectorState& s, bool enabled);

 private:
  void solveMapFree(OdometryCorrectorState& s) const;
  void solveMap(OdometryCorrectorState& s) const;

  OdometryCorrectionOptions o_;
  BearingSensor sensor_;
  std::vector<std::pair<int, Eigen::Vector2d>> map_;  // map mode: (id, position), id ascending
  double translationScale_ = 1.0;
  bool mapMode_ = false;
  double noisePerRad_ = 0.0, noisePerM_ = 0.0;
};

// The heading noise of a motion model (setHeadingNoise): FSR (alpha_rot, alpha_rot_for); RFR
// (rfr_alpha1, rfr_alpha2), its rotations' noise taken once.
std::pair<double, double> odometryHeadingNoise(const MotionOptions& m);

// The bearing sensor the corrector sees on a log: the log's bearing sensor, or (camera logs)
// the camera's horizontal field of view on its mount, features turned into bearings by
// pixelBearing (camera.h). A default sensor when the log has neither.
BearingSensor odometryCorrectorSensor(const Dataset& d);

// interpolateOdometry: odometry.h (included here for its users).

// What a filter's motion model is fed for the odometry step from odomPrev to odomCur (MCL and
// SLAM): the step's FSR components, through `applied` when the correction is on (its estimate
// then replaces the fixed rotation factor), times the fixed factors scale_for (forward and
// side) and scale_rot, composed onto odomPrev. applied = nullptr: correction off.
Pose2 odometryTarget(const Pose2& odomPrev, const Pose2& odomCur, const OdometryErrorModel* applied,
                     double scale_for, double scale_rot);

// The corrector alone over a bearing log (no filter): per frame, its sightings with the
// odometry at each observation's time minus odom_delay_s, then endFrame at the frame's time.
// One result per frame (the estimate after that frame), with its time. Observations without a
// landmark id are ignored. Throws Error when the log has no bearing sensor.
struct OdometryCorrectionRun {
  std::vector<double> t;
  std::vector<OdometryCorrectionResult> results;
};
// Writes a run as CSV: t,turn_scale,drift_rad_per_m,objective,window_sightings,
// window_landmarks,iterations,turn_scale_sigma,applied (one line per frame; the sigma empty
// while it is infinite, applied 0 or 1). Throws Error naming the file on failure.
void writeOdometryCorrectionCsv(const std::string& path, const OdometryCorrectionRun& run);
// In map mode (odometry_mode map; the log needs a landmark map) the corrector gets
// the log's map, translation_scale, and its pose once, at the first frame: the first frame's
// ground truth (as MCL's tracking starts) or, without one, its odometry pose; it then carries
// the pose itself (a lost pose is not recovered: no filter hands a new one).
OdometryCorrectionRun runOdometryCorrection(const Dataset& d, const OdometryCorrectionOptions& o,
                                            double odom_delay_s = 0.0,
                                            double translation_scale = 1.0);

// The error model that best explains the ground truth (evaluation only: it uses the truth).
// The log is cut into consecutive, non-overlapping windows of window_s (frames with ground
// truth only; a window with a frame without one is skipped); per window, the odometry's heading
// change and forward length (odometry read at t - odom_delay_s, summed over the frames' FSR
// steps) and the ground truth's heading change. The truth is predicted from the odometry, as
// the filters do: least squares of  dtheta_true = (dtheta_odom - d * length) / s  (linear in
// 1/s and d/s) over the windows (turn scale only, d = 0, when fit_drift is false). Throws Error
// with fewer than 3 windows.
struct OdometryFit {
  OdometryErrorModel model;
  int windows = 0;
  double rms_rad = 0.0;  // RMS of the fit's heading residual per window
};
OdometryFit fitOdometryToGroundTruth(const Dataset& d, double odom_delay_s, double window_s,
                                     bool fit_drift = true);

}  // namespace monoscope
