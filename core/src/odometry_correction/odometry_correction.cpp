// Odometry correction: the error model, the window objective, the damped Gauss-Newton solve.
#include "monoscope/odometry_correction.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <iomanip>
#include <limits>
#include <map>

#include <Eigen/Dense>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"
#include "monoscope/levenberg_marquardt.h"

namespace monoscope {

const std::array<const char*, OdometryErrorModel::kSize> OdometryErrorModel::kNames = {
    "turn_scale", "drift_rad_per_m"};

ParamModule OdometryCorrectionOptions::paramModule() {
  return {"odometry", "Odometry correction",
          MONOSCOPE_PARAM_DEFS(MONOSCOPE_ODOMETRY_PARAMS, "odometry"), {}};
}

OdometryCorrectionOptions OdometryCorrectionOptions::fromParams(const ParamSet& p_) {
  OdometryCorrectionOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_ODOMETRY_PARAMS)
  return o_;
}

void OdometryCorrectionOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const OdometryCorrectionOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_ODOMETRY_PARAMS)
}

bool OdometryCorrectionOptions::IsValid(std::string* why_) const {
  const OdometryCorrectionOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_ODOMETRY_PARAMS)
  return true;
}

// ---------------------------------------------------------------- model

FsrStep OdometryErrorModel::correct(const FsrStep& m) const {
  FsrStep t = m;
  t.rot_rad = (m.rot_rad - drift_rad_per_m * std::fabs(m.forward_m)) / turn_scale;
  return t;
}

FsrStep OdometryErrorModel::bias(const FsrStep& t) const {
  FsrStep m = t;
  m.rot_rad = turn_scale * t.rot_rad + drift_rad_per_m * std::fabs(t.forward_m);
  return m;
}

Pose2 OdometryErrorModel::apply(const Pose2& from, const Pose2& odomPrev,
                                const Pose2& odomCur) const {
  const FsrStep c = correct(decomposeFsr(odomPrev, odomCur));
  return from.compose(c.side_m, c.forward_m, c.rot_rad);
}

std::vector<Pose2> correctTrack(const std::vector<Pose2>& odometry, const OdometryErrorModel& m) {
  std::vector<Pose2> out;
  out.reserve(odometry.size());
  for (std::size_t k = 0; k < odometry.size(); ++k)
    out.push_back(k == 0 ? odometry[0] : m.apply(out.back(), odometry[k - 1], odometry[k]));
  return out;
}

// ---------------------------------------------------------------- objective

namespace {

using Vec = OdometryErrorModel::Vector;

constexpr double kMinScale = 0.5, kMaxScale = 2.0, kMaxDrift = 0.5;
constexpr int kMaxDampingTries = 8;

// One landmark's sightings: (window entry, bearing).
struct Track {
  int id = -1;
  std::vector<std::pair<std::size_t, double>> z;
};

std::vector<Pose2> integrate(const std::deque<OdometryWindowEntry>& w, const OdometryErrorModel& m) {
  std::vector<Pose2> p;
  p.reserve(w.size());
  for (std::size_t k = 0; k < w.size(); ++k)
    p.push_back(k == 0 ? Pose2() : m.apply(p.back(), w[k - 1].odom, w[k].odom));
  return p;
}

// Ray direction in the beta convention (unit vector (-sin a, cos a)).
double rayAngle(const BearingSensor& s, const Pose2& pose, double bearing) {
  return pose.beta + s.yaw_rad + bearing;
}

// Least-squares triangulation (least squared distances to the rays); false if singular.
bool triangulate(const BearingSensor& s, const std::vector<Pose2>& poses, const Track& tr,
                 Eigen::Vector2d* x) {
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (const auto& [k, z] : tr.z) {
    const double a = rayAngle(s, poses[k], z);
    const Eigen::Vector2d n(std::cos(a), std::sin(a));
    const Eigen::Vector2d p = s.position(poses[k]);
    A += n * n.transpose();
    b += n * n.dot(p);
  }
  const double det = A.determinant();
  if (!(std::fabs(det) > 1e-12 * std::max(1.0, A.trace() * A.trace()))) return false;
  *x = A.inverse() * b;
  return true;
}

// The landmarks usable at poses: enough sightings, enough parallax, in front of every ray.
std::vector<Track> selectTracks(const BearingSensor& s, const OdometryCorrectionOptions& o,
                                const std::deque<OdometryWindowEntry>& w,
                                const std::vector<Pose2>& poses) {
  std::map<int, Track> byId;
  for (std::size_t k = 0; k < w.size(); ++k)
    for (const auto& z : w[k].sightings) {
      Track& t = byId[z.id];
      t.id = z.id;
      t.z.emplace_back(k, z.bearing_rad);
    }
  std::vector<Track> out;
  for (auto& [id, t] : byId) {
    if (static_cast<int>(t.z.size()) < o.odometry_min_sightings) continue;
    const double a0 = rayAngle(s, poses[t.z[0].first], t.z[0].second);
    double lo = 0.0, hi = 0.0;
    for (const auto& [k, z] : t.z) {
      const double d = wrapPi(rayAngle(s, poses[k], z) - a0);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    if (hi - lo < o.odometry_min_parallax_rad) continue;
    Eigen::Vector2d x;
    if (!triangulate(s, poses, t, &x)) continue;
    bool ahead = true;
    for (const auto& [k, z] : t.z) {
      const double a = rayAngle(s, poses[k], z);
      const Eigen::Vector2d u(-std::sin(a), std::cos(a));
      if (u.dot(x - s.position(poses[k])) <= 0.0) ahead = false;
    }
    if (ahead) out.push_back(std::move(t));
  }
  return out;
}

// Residuals of the selected tracks at model m (in track order, sightings in window order).
Eigen::VectorXd residuals(const BearingSensor& s, const std::deque<OdometryWindowEntry>& w,
                          const std::vector<Track>& tracks, const OdometryErrorModel& m) {
  const std::vector<Pose2> poses = integrate(w, m);
  std::size_t n = 0;
  for (const auto& t : tracks) n += t.z.size();
  Eigen::VectorXd r(static_cast<Eigen::Index>(n));
  Eigen::Index i = 0;
  for (const auto& t : tracks) {
    Eigen::Vector2d x;
    const bool ok = triangulate(s, poses, t, &x);
    for (const auto& [k, z] : t.z) r(i++) = ok ? wrapPi(z - s.bearing(poses[k], x)) : kPi;
  }
  return r;
}

double huber(double r, double k) {
  const double a = std::fabs(r);
  return a <= k ? r * r : 2.0 * k * a - k * k;
}

double huberSum(const Eigen::VectorXd& r, double k) {
  double f = 0.0;
  for (Eigen::Index i = 0; i < r.size(); ++i) f += huber(r(i), k);
  return f;
}

template <int N>
Eigen::Matrix<double, N, 1> clampParams(Eigen::Matrix<double, N, 1> v) {
  v(0) = std::clamp(v(0), kMinScale, kMaxScale);
  v(1) = std::clamp(v(1), -kMaxDrift, kMaxDrift);
  return v;
}

// The damped, Huber-reweighted Gauss-Newton solve (docs/odometry.md, "Solver") over N
// parameters (s, d, and in map mode the window's start pose x, y, beta) with the Gaussian prior
// (prev, prior), as a Levenberg-Marquardt problem (levenberg_marquardt.h). eval(theta) gives
// the residuals; h the central-difference steps.
template <int N>
struct LmResult {
  Eigen::Matrix<double, N, 1> theta;
  Eigen::Matrix<double, N, N> H;  // J^T W J + prior at the last linearisation
  Eigen::VectorXd r;
  int iterations = 0;
};

template <int N, typename Eval>
class WindowProblem final : public LmProblem {
 public:
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  WindowProblem(const OdometryCorrectionOptions& o, const VecN& theta, const VecN& prev,
                const MatN& prior, const VecN& h, const Eval& eval)
      : theta(theta), H(prior), o_(o), prev_(prev), prior_(prior), h_(h), eval_(eval) {}

  double Cost() override {
    r = eval_(theta);
    return huberSum(r, o_.odometry_huber_rad) + priorTerm(theta);
  }
  void Linearize() override {
    const double k = o_.odometry_huber_rad;
    Eigen::MatrixXd J(r.size(), N);
    for (int j = 0; j < N; ++j) {
      VecN a = theta, b = theta;
      a(j) += h_(j);
      b(j) -= h_(j);
      J.col(j) = (eval_(a) - eval_(b)) / (2.0 * h_(j));
    }
    Eigen::VectorXd w(r.size());
    for (Eigen::Index i = 0; i < r.size(); ++i)
      w(i) = std::fabs(r(i)) <= k ? 1.0 : k / std::fabs(r(i));
    H = J.transpose() * w.asDiagonal() * J + prior_;
    g_ = J.transpose() * w.asDiagonal() * r + prior_ * priorError(theta);
    if (!o_.odometry_estimate_drift) {  // d held: its row and column out of the problem
      H.row(1).setZero();
      H.col(1).setZero();
      H(1, 1) = 1.0;
      g_(1) = 0.0;
    }
    eps_ = 1e-12 * std::max(1e-30, H.trace());
  }
  bool SolveDamped(double lambda) override {
    MatN A = H;
    A.diagonal() += lambda * H.diagonal() + VecN::Constant(eps_);
    // r = z - prediction, so J = dr/dtheta and the Gauss-Newton step is -(J'WJ)^-1 J'W r.
    cand_ = clampParams<N>(theta - A.ldlt().solve(g_));
    return true;
  }
  double CandidateCost() override {
    rc_ = eval_(cand_);
    return huberSum(rc_, o_.odometry_huber_rad) + priorTerm(cand_);
  }
  void Accept() override {
    step_ = cand_ - theta;
    theta = cand_;
    r = std::move(rc_);
  }
  // The stopping rule on s and d only (odometry_tolerance).
  double StepNorm() const override { return std::max(std::fabs(step_(0)), std::fabs(step_(1))); }

  VecN theta;
  MatN H;  // J^T W J + prior at the last linearisation
  Eigen::VectorXd r;

 private:
  VecN priorError(const VecN& v) const {
    VecN e = v - prev_;
    if (N == 5) e(N - 1) = wrapPi(e(N - 1));  // map mode: the start heading
    return e;
  }
  double priorTerm(const VecN& v) const {
    const VecN e = priorError(v);
    return e.dot(prior_ * e);
  }

  const OdometryCorrectionOptions& o_;
  const VecN prev_;
  const MatN prior_;
  const VecN h_;
  const Eval& eval_;
  VecN g_ = VecN::Zero(), cand_ = VecN::Zero(), step_ = VecN::Zero();
  double eps_ = 0.0;
  Eigen::VectorXd rc_;
};

template <int N, typename Eval>
LmResult<N> dampedGaussNewton(const OdometryCorrectionOptions& o, Eigen::Matrix<double, N, 1> theta,
                              const Eigen::Matrix<double, N, 1>& prev,
                              const Eigen::Matrix<double, N, N>& prior,
                              const Eigen::Matrix<double, N, 1>& h, const Eval& eval) {
  WindowProblem<N, Eval> problem(o, theta, prev, prior, h, eval);
  LmOptions lo;
  lo.initial_lambda = 1e-3;
  lo.lambda_decrease = 10.0;
  lo.lambda_increase = 10.0;
  lo.max_lambda = std::numeric_limits<double>::infinity();
  lo.max_consecutive_rejections = kMaxDampingTries;
  lo.max_steps_kept = o.odometry_max_iterations;
  lo.max_iterations = o.odometry_max_iterations * kMaxDampingTries;
  lo.function_tolerance = 0.0;
  lo.parameter_tolerance = o.odometry_tolerance;
  const LmSummary s = solveLevenbergMarquardt(lo, problem);
  LmResult<N> out;
  out.theta = problem.theta;
  out.H = problem.H;
  out.r = std::move(problem.r);
  out.iterations = s.steps_kept;
  return out;
}

// Map mode: one corrected odometry step with the filter's translation factor.
Pose2 mapStep(const OdometryErrorModel& m, double scaleFor, const Pose2& from,
              const Pose2& odomPrev, const Pose2& odomCur) {
  const FsrStep c = m.correct(decomposeFsr(odomPrev, odomCur));
  return from.compose(c.side_m * scaleFor, c.forward_m * scaleFor, c.rot_rad);
}

using MapPoints = std::vector<std::pair<int, Eigen::Vector2d>>;

const Eigen::Vector2d* findPoint(const MapPoints& map, int id) {
  const auto it = std::lower_bound(map.begin(), map.end(), id,
                                   [](const auto& e, int v) { return e.first < v; });
  return it != map.end() && it->first == id ? &it->second : nullptr;
}

// Map mode residuals: the window integrated from start, every sighting of a map landmark.
Eigen::VectorXd mapResiduals(const BearingSensor& s, const MapPoints& map, double scaleFor,
                             const std::deque<OdometryWindowEntry>& w, const Pose2& start,
                             const OdometryErrorModel& m, int* landmarks = nullptr,
                             std::size_t first = 0) {
  std::vector<double> r;
  std::vector<int> ids;
  Pose2 pose = start;
  for (std::size_t k = first; k < w.size(); ++k) {
    if (k > first) pose = mapStep(m, scaleFor, pose, w[k - 1].odom, w[k].odom);
    for (const auto& z : w[k].sightings) {
      const Eigen::Vector2d* x = findPoint(map, z.id);
      if (!x) continue;
      r.push_back(wrapPi(z.bearing_rad - s.bearing(pose, *x)));
      ids.push_back(z.id);
    }
  }
  if (landmarks) {
    std::sort(ids.begin(), ids.end());
    *landmarks = static_cast<int>(std::unique(ids.begin(), ids.end()) - ids.begin());
  }
  return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

double medianAbs(const Eigen::VectorXd& r) {
  if (r.size() == 0) return 0.0;
  std::vector<double> a(r.data(), r.data() + r.size());
  for (double& v : a) v = std::fabs(v);
  const auto mid = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
  std::nth_element(a.begin(), mid, a.end());
  return *mid;
}

}  // namespace

// ---------------------------------------------------------------- corrector

OdometryCorrector::OdometryCorrector(const OdometryCorrectionOptions& o,
                                     const BearingSensor& sensor, const LandmarkMap* map,
                                     double translation_scale)
    : o_(o), sensor_(sensor), translationScale_(translation_scale) {
  std::string why;
  if (!o_.IsValid(&why)) throw Error(why);
  mapMode_ = o_.odometry_mode == "map";
  if (mapMode_ && !(map && !map->empty()))
    throw Error("odometry_mode: 'map' needs a landmark map, and there is none here (slam builds "
                "its own map: use map-free)");
  if (mapMode_) {
    for (const Landmark& l : map->landmarks) map_.emplace_back(l.id, l.position.head<2>());
    std::sort(map_.begin(), map_.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
  }
}

namespace {
// The two parts of OdometryCorrectorState::turn_scale_sigma (endFrame adds them).
// The turn scale's variance from the bearings: the residual variance F / (n - p), p the
// solve's unknowns, times the (s, s) entry of the inverse of the information the commit
// carries (the window's and the prior's). +inf when too few sightings or singular.
double bearingTurnScaleVariance(const OdometryCorrectorState& s, int unknowns) {
  const double inf = std::numeric_limits<double>::infinity();
  if (!s.solved || s.used_sightings <= unknowns) return inf;
  const double var = s.objective / (s.used_sightings - unknowns);
  const Eigen::Matrix2d H = s.info + s.prior_info;
  if (H(1, 1) > 1e-12 * std::fabs(H(0, 0))) {
    const double det = H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0);
    return det > 0.0 ? var * H(1, 1) / det : inf;
  }
  return H(0, 0) > 0.0 ? var / H(0, 0) : inf;  // drift held (odometry_estimate_drift off)
}

// What the window's turns tell of s against the odometry's heading noise: the least-squares
// fit of the odometry turns r_k on the true ones has the variance sum r_k^2 sigma_k^2 /
// (sum r_k^2)^2, sigma_k = perRad |r_k| + perM |f_k|; its inverse is returned (0 without turns).
double headingNoiseInformation(const std::deque<OdometryWindowEntry>& w, double perRad,
                               double perM) {
  double r2 = 0.0, r2s2 = 0.0;
  for (std::size_t k = 1; k < w.size(); ++k) {
    const FsrStep st = decomposeFsr(w[k - 1].odom, w[k].odom);
    const double sk = perRad * std::fabs(st.rot_rad) + perM * std::fabs(st.forward_m);
    r2 += st.rot_rad * st.rot_rad;
    r2s2 += st.rot_rad * st.rot_rad * sk * sk;
  }
  if (!(r2 > 0.0)) return 0.0;
  return r2s2 > 0.0 ? r2 * r2 / r2s2 : std::numeric_limits<double>::infinity();
}
}  // namespace

OdometryCorrectorState OdometryCorrector::initialState() const {
  OdometryCorrectorState s;
  s.model.turn_scale = o_.odometry_init_turn_scale;
  s.model.drift_rad_per_m = o_.odometry_init_drift_rad_per_m;
  s.prior_model = s.model.vector();
  s.applied = s.model;
  return s;
}

void OdometryCorrector::add(OdometryCorrectorState& s, double t, const Pose2& odom,
                            const std::vector<OdometrySighting>& z) const {
  OdometryWindowEntry e;
  e.t = t;
  e.odom = odom;
  for (const auto& q : z)
    if (q.id >= 0) e.sightings.push_back(q);
  s.window.push_back(std::move(e));
  while (!s.window.empty() && s.window.front().t < t - o_.odometry_window_s) {
    if (s.anchored && s.window.size() > 1)  // the pose moves on to the next first entry
      s.anchor = mapStep(s.model, translationScale_, s.anchor, s.window[0].odom, s.window[1].odom);
    s.window.pop_front();
  }
}

void OdometryCorrector::anchor(OdometryCorrectorState& s, const Pose2& pose,
                               const Eigen::Matrix3d* cov) const {
  if (!mapMode_ || s.window.empty()) return;
  if (o_.odometry_pose_prior && cov && cov->trace() > 0.0) {  // a prior for windows from here
    OdometryWindowEntry& e = s.window.back();
    e.has_pose = true;
    e.pose = pose;
    e.pose_cov = *cov;
  }
  if (s.anchored) return;
  while (s.window.size() > 1) s.window.pop_front();
  s.anchor = pose;
  s.anchored = true;
}

bool OdometryCorrector::endFrame(OdometryCorrectorState& s, double t, const Pose2& odom) const {
  if (s.window.empty() || s.window.back().t < t) add(s, t, odom, {});
  if (!s.started) {
    s.started = true;
    s.last_commit_t = t;
  }
  ++s.frames;
  if (s.frames % static_cast<std::size_t>(o_.odometry_update_every) != 0) return false;
  if (mapMode_ && !s.anchored) return false;
  solve(s);
  // The turn scale's standard error: the bearings' part and the odometry noise's part (the
  // committed windows' information and this window's), in quadrature.
  const bool noise = noisePerRad_ > 0.0 || noisePerM_ > 0.0;
  const double wInfo = noise ? headingNoiseInformation(s.window, noisePerRad_, noisePerM_) : 0.0;
  const double odoVar = noise ? 1.0 / (s.odo_info + wInfo) : 0.0;
  s.turn_scale_sigma = std::sqrt(bearingTurnScaleVariance(s, mapMode_ ? 5 : 2) + odoVar);
  if (s.solved && t - s.last_commit_t >= o_.odometry_window_s) {
    s.prior_model = s.model.vector();
    s.prior_info = o_.odometry_memory * (s.info + s.prior_info);
    s.odo_info = o_.odometry_memory * (s.odo_info + wInfo);
    s.last_commit_t = t;
    s.committed = true;
    ++s.commits;
    const double cap = o_.odometry_commit_max_sigma;
    if (cap <= 0.0 || s.turn_scale_sigma <= cap)
      s.supported = true;
    else if (!s.supported)
      ++s.withheld;
  }
  if (s.committed && s.supported) s.applied = s.model;
  return true;
}

OdometryObjective OdometryCorrector::objective(const std::deque<OdometryWindowEntry>& window,
                                               const OdometryErrorModel& m) const {
  OdometryObjective out;
  const std::vector<Track> tracks = selectTracks(sensor_, o_, window, integrate(window, m));
  const Eigen::VectorXd r = residuals(sensor_, window, tracks, m);
  out.value = huberSum(r, o_.odometry_huber_rad);
  out.sightings = static_cast<int>(r.size());
  out.landmarks = static_cast<int>(tracks.size());
  out.residuals_rad.assign(r.data(), r.data() + r.size());
  return out;
}

OdometryObjective OdometryCorrector::mapObjective(const std::deque<OdometryWindowEntry>& window,
                                                  const Pose2& start,
                                                  const OdometryErrorModel& m) const {
  if (!mapMode_) throw Error("odometry correction: mapObjective without a map (map-free mode)");
  OdometryObjective out;
  const Eigen::VectorXd r =
      mapResiduals(sensor_, map_, translationScale_, window, start, m, &out.landmarks);
  out.value = huberSum(r, o_.odometry_huber_rad);
  out.sightings = static_cast<int>(r.size());
  out.residuals_rad.assign(r.data(), r.data() + r.size());
  return out;
}

void OdometryCorrector::solve(OdometryCorrectorState& s) const {
  if (mapMode_)
    solveMap(s);
  else
    solveMapFree(s);
}

void OdometryCorrector::solveMapFree(OdometryCorrectorState& s) const {
  const std::vector<Track> tracks =
      selectTracks(sensor_, o_, s.window, integrate(s.window, s.model));
  s.iterations = 0;
  if (static_cast<int>(tracks.size()) < o_.odometry_min_landmarks) return;
  auto eval = [&](const Vec& v) {
    return residuals(sensor_, s.window, tracks, OdometryErrorModel::fromVector(v));
  };
  const LmResult<2> lm = dampedGaussNewton<2>(o_, s.model.vector(), s.prior_model, s.prior_info,
                                              Vec(1e-6, 1e-7), eval);
  s.iterations = lm.iterations;
  s.model = OdometryErrorModel::fromVector(lm.theta);
  s.info = lm.H - s.prior_info;
  s.objective = huberSum(lm.r, o_.odometry_huber_rad);
  s.used_sightings = static_cast<int>(lm.r.size());
  s.used_landmarks = static_cast<int>(tracks.size());
  s.solved = true;
}

void OdometryCorrector::solveMap(OdometryCorrectorState& s) const {
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  s.iterations = 0;
  // The window starts at its first entry with a filter pose (prior on it), else at its first.
  std::size_t first = 0;
  while (first < s.window.size() && !s.window[first].has_pose) ++first;
  if (first == s.window.size()) first = 0;
  Pose2 start = s.anchor;
  for (std::size_t k = 0; k < first; ++k)
    start = mapStep(s.model, translationScale_, start, s.window[k].odom, s.window[k + 1].odom);
  const OdometryWindowEntry& e0 = s.window[first];
  Mat5 prior = Mat5::Zero();
  prior.topLeftCorner<2, 2>() = s.prior_info;
  Vec5 prev;
  prev << s.prior_model, start.x, start.y, start.beta;
  if (e0.has_pose) {
    start = e0.pose;
    prev.tail<3>() << start.x, start.y, start.beta;
    // The filter's covariance, regularised by (1 mm)^2, (1 mrad)^2.
    prior.bottomRightCorner<3, 3>() = (e0.pose_cov + 1e-6 * Eigen::Matrix3d::Identity()).inverse();
  }
  int landmarks = 0;
  mapResiduals(sensor_, map_, translationScale_, s.window, start, s.model, &landmarks, first);
  if (landmarks < o_.odometry_min_landmarks) {
    s.info.setZero();  // a commit now adds nothing
    return;
  }
  // theta = (s, d, x, y, beta): the window's first entry at (x, y, beta).
  auto split = [](const Vec5& v, OdometryErrorModel* m, Pose2* p) {
    *m = OdometryErrorModel::fromVector(v.head<2>());
    *p = Pose2(v(2), v(3), v(4));
  };
  auto eval = [&](const Vec5& v) {
    OdometryErrorModel m;
    Pose2 p;
    split(v, &m, &p);
    return mapResiduals(sensor_, map_, translationScale_, s.window, p, m, nullptr, first);
  };
  Vec5 theta0;
  theta0 << s.model.turn_scale, s.model.drift_rad_per_m, start.x, start.y, start.beta;
  Vec5 h;
  h << 1e-6, 1e-7, 1e-6, 1e-6, 1e-7;
  const LmResult<5> lm = dampedGaussNewton<5>(o_, theta0, prev, prior, h, eval);
  if (medianAbs(lm.r) > o_.odometry_lost_rad) {  // the pose is wrong: wait for a new one
    s.anchored = false;
    ++s.lost;
    s.info.setZero();
    return;
  }
  s.iterations = lm.iterations;
  Pose2 solved;
  split(lm.theta, &s.model, &solved);
  // The carried pose is the window's first entry's: the entries before `first` (observations
  // of a frame before its pose) are dropped.
  s.anchor = Pose2(solved.x, solved.y, wrapTwoPi(solved.beta));
  s.window.erase(s.window.begin(), s.window.begin() + static_cast<std::ptrdiff_t>(first));
  // What this window says about (s, d): J^T W J (and the start pose's prior) with the start
  // pose marginalised out.
  Mat5 A = lm.H;
  A.topLeftCorner<2, 2>() -= s.prior_info;
  const Eigen::Matrix3d App = A.bottomRightCorner<3, 3>() +
                              Eigen::Matrix3d::Identity() * 1e-12 * std::max(1e-30, A.trace());
  s.info = A.topLeftCorner<2, 2>() -
           A.topRightCorner<2, 3>() * App.ldlt().solve(A.bottomLeftCorner<3, 2>());
  s.objective = huberSum(lm.r, o_.odometry_huber_rad);
  s.used_sightings = static_cast<int>(lm.r.size());
  s.used_landmarks = landmarks;
  s.solved = true;
}

OdometryCorrectionResult OdometryCorrector::result(const OdometryCorrectorState& s, bool enabled) {
  OdometryCorrectionResult r;
  r.enabled = enabled;
  r.turn_scale = s.model.turn_scale;
  r.drift_rad_per_m = s.model.drift_rad_per_m;
  r.objective = s.objective;
  r.window_sightings = s.used_sightings;
  r.window_landmarks = s.used_landmarks;
  r.iterations = s.iterations;
  r.turn_scale_sigma = s.turn_scale_sigma;
  r.applied = s.committed && s.supported;
  r.withheld = s.withheld;
  return r;
}

void appendOdometryMetrics(const OdometryCorrectionResult& r,
                           std::vector<std::pair<std::string, double>>* metrics) {
  if (!r.enabled) return;
  metrics->emplace_back("odo_turn_scale", r.turn_scale);
  metrics->emplace_back("odo_drift_rad_per_m", r.drift_rad_per_m);
  metrics->emplace_back("odo_objective", r.objective);
}

// ---------------------------------------------------------------- standalone run

Pose2 odometryTarget(const Pose2& odomPrev, const Pose2& odomCur, const OdometryErrorModel* applied,
                     double scale_for, double scale_rot) {
  FsrStep st = decomposeFsr(odomPrev, odomCur);
  double rotScale = scale_rot;
  if (applied) {
    st = applied->correct(st);
    rotScale = 1.0;
  }
  return odomPrev.compose(st.side_m * scale_for, st.forward_m * scale_for, st.rot_rad * rotScale);
}

void writeOdometryCorrectionCsv(const std::string& path, const OdometryCorrectionRun& run) {
  std::ostringstream f;
  f.precision(10);
  f << "t,turn_scale,drift_rad_per_m,objective,window_sightings,window_landmarks,iterations,"
       "turn_scale_sigma,applied\n";
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    const OdometryCorrectionResult& r = run.results[k];
    // Times with 6 decimals: logs stamp in Unix seconds, which 10 digits cut to the second.
    f << std::fixed << std::setprecision(6) << run.t[k] << std::defaultfloat
      << std::setprecision(10) << ',' << r.turn_scale << ',' << r.drift_rad_per_m << ',' << r.objective << ','
      << r.window_sightings << ',' << r.window_landmarks << ',' << r.iterations << ',';
    if (std::isfinite(r.turn_scale_sigma)) f << r.turn_scale_sigma;
    f << ',' << (r.applied ? 1 : 0) << '\n';
  }
  writeFileAtomic(path, f.str());
}

void OdometryCorrector::setHeadingNoise(double per_rad_turned, double per_m) {
  if (!(per_rad_turned >= 0.0) || !(per_m >= 0.0) || !std::isfinite(per_rad_turned) ||
      !std::isfinite(per_m))
    throw Error("odometry correction: the heading noise must be finite and >= 0");
  noisePerRad_ = per_rad_turned;
  noisePerM_ = per_m;
}

std::pair<double, double> odometryHeadingNoise(const MotionOptions& m) {
  if (m.motion_model == "rfr") return {m.rfr_alpha1, m.rfr_alpha2};
  return {m.alpha_rot, m.alpha_rot_for};
}

BearingSensor odometryCorrectorSensor(const Dataset& d) {
  if (d.bearingSensor()) return *d.bearingSensor();
  BearingSensor b;
  if (d.camera()) {
    const PinholeCamera& c = *d.camera();
    b.fov_half_rad = std::atan2(0.5 * c.width, c.fx);
    b.forward_m = d.mount().forward_m;
    b.yaw_rad = d.mount().yaw_rad;
  }
  return b;
}

OdometryCorrectionRun runOdometryCorrection(const Dataset& d, const OdometryCorrectionOptions& o,
                                            double odom_delay_s, double translation_scale) {
  if (!d.bearingSensor())
    throw Error(d.name() + ": odometry correction needs bearing observations; this log has none");
  const OdometryCorrector c(o, *d.bearingSensor(), d.landmarks() ? &*d.landmarks() : nullptr,
                            translation_scale);
  OdometryCorrectorState s = c.initialState();
  std::vector<double> times;
  std::vector<Pose2> odom;
  for (std::size_t k = 0; k < d.size(); ++k) {
    times.push_back(d.frame(k).t);
    odom.push_back(d.frame(k).odometry);
  }
  OdometryCorrectionRun run;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& f = d.frame(k);
    std::size_t g = 0;
    while (g < f.bearings.size()) {
      std::size_t h = g;
      std::vector<OdometrySighting> z;
      for (; h < f.bearings.size() && f.bearings[h].t - f.bearings[g].t <= 1e-9; ++h)
        z.push_back({f.bearings[h].landmark_id, f.bearings[h].bearing_rad});
      c.add(s, f.bearings[g].t, interpolateOdometry(times, odom, f.bearings[g].t - odom_delay_s), z);
      g = h;
    }
    c.endFrame(s, f.t, interpolateOdometry(times, odom, f.t - odom_delay_s));
    if (k == 0) c.anchor(s, f.ground_truth ? *f.ground_truth : f.odometry);
    run.t.push_back(f.t);
    run.results.push_back(OdometryCorrector::result(s, true));
  }
  return run;
}

OdometryFit fitOdometryToGroundTruth(const Dataset& d, double odom_delay_s, double window_s,
                                     bool fit_drift) {
  std::vector<double> times;
  std::vector<Pose2> odom;
  for (std::size_t k = 0; k < d.size(); ++k) {
    times.push_back(d.frame(k).t);
    odom.push_back(d.frame(k).odometry);
  }
  std::vector<Eigen::Vector2d> rows;  // (odometry heading change, odometry forward length)
  std::vector<double> rhs;            // true heading change
  std::size_t k = 0;
  while (k < d.size()) {
    if (!d.frame(k).ground_truth) {
      ++k;
      continue;
    }
    double turned = 0.0, odoTurn = 0.0, odoLength = 0.0;
    std::size_t j = k;
    bool ok = true;
    while (j + 1 < d.size() && d.frame(j).t - d.frame(k).t < window_s) {
      const Frame& a = d.frame(j);
      const Frame& b = d.frame(j + 1);
      if (!b.ground_truth) {
        ok = false;
        break;
      }
      // Summed over the frames, so turns of more than pi add up.
      turned += wrapPi(b.ground_truth->beta - a.ground_truth->beta);
      const FsrStep st = decomposeFsr(interpolateOdometry(times, odom, a.t - odom_delay_s),
                                      interpolateOdometry(times, odom, b.t - odom_delay_s));
      odoTurn += st.rot_rad;
      odoLength += std::fabs(st.forward_m);
      ++j;
    }
    if (ok && d.frame(j).t - d.frame(k).t >= window_s) {
      rows.emplace_back(odoTurn, odoLength);
      rhs.push_back(turned);
    }
    k = j + 1;
  }
  if (rows.size() < 3)
    throw Error(d.name() + ": fewer than 3 windows of " + std::to_string(window_s) +
                " s with ground truth to fit the odometry error");
  // true = (odo - d * length) / s = (1/s) odo - (d/s) length: linear in (1/s, -d/s).
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    A += rows[i] * rows[i].transpose();
    b += rows[i] * rhs[i];
  }
  Eigen::Vector2d x(b(0) / A(0, 0), 0.0);
  if (fit_drift) x = A.ldlt().solve(b);
  OdometryFit f;
  f.model = {1.0 / x(0), -x(1) / x(0)};
  double se = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double e = rhs[i] - x.dot(rows[i]);
    se += e * e;
  }
  f.windows = static_cast<int>(rows.size());
  f.rms_rad = std::sqrt(se / static_cast<double>(rows.size()));
  return f;
}

}  // namespace monoscope
