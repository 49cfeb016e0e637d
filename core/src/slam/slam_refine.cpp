// Bundle adjustment of a finished camera-log SLAM run (slam_refine.h).
#include "monoscope/slam_refine.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "monoscope/error.h"
#include "monoscope/levenberg_marquardt.h"
#include "monoscope/odometry_correction.h"

namespace monoscope {

bool SlamRefineOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(pixel_sigma_px > 0.0) || !std::isfinite(pixel_sigma_px))
    return fail("pixel_sigma_px must be a finite number > 0");
  if (!(huber_k > 0.0) || !std::isfinite(huber_k)) return fail("huber_k must be a finite number > 0");
  if (!(odometry_floor_m > 0.0) || !std::isfinite(odometry_floor_m))
    return fail("odometry_floor_m must be a finite number > 0");
  if (!(odometry_floor_rad > 0.0) || !std::isfinite(odometry_floor_rad))
    return fail("odometry_floor_rad must be a finite number > 0");
  if (!(landmark_prior_sigma_m > 0.0) || !std::isfinite(landmark_prior_sigma_m))
    return fail("landmark_prior_sigma_m must be a finite number > 0");
  if (min_observations < 2) return fail("min_observations must be >= 2");
  if (max_window_frames < 8) return fail("max_window_frames must be >= 8");
  if (!(relative_tolerance >= 0.0 && relative_tolerance <= 1.0))
    return fail("relative_tolerance must be in [0, 1]");
  return true;
}

Eigen::Vector3d fsrIncrement(const Pose2& a, const Pose2& b, Eigen::Matrix3d* J_a,
                             Eigen::Matrix3d* J_b) {
  // Pose2::compose(side, forward, rot): position += side (c, s) + forward (-s, c).
  const double c = std::cos(a.beta), s = std::sin(a.beta);
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double side = c * dx + s * dy;
  const double fwd = -s * dx + c * dy;
  const double rot = wrapPi(b.beta - a.beta);
  if (J_a) *J_a << -c, -s, fwd, s, -c, -side, 0.0, 0.0, -1.0;
  if (J_b) *J_b << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
  return {side, fwd, rot};
}

namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;


struct Problem {
  const PinholeCamera& cam;
  const CameraMount& mount;
  const SlamRefineOptions& o;
  std::vector<Eigen::Vector3d> odoInc;    // per step k -> k+1
  std::vector<Eigen::Vector3d> odoSigma;
  std::vector<Eigen::Vector3d> prior;     // landmark prior means
  // Factors grouped by landmark (only refined landmarks).
  std::vector<std::vector<std::pair<std::size_t, Eigen::Vector2d>>> obs;  // (frame, uv)
};

double huberCost(double r2, double k) {
  const double r = std::sqrt(r2);
  return r <= k ? 0.5 * r2 : k * (r - 0.5 * k);
}

// The free unknowns of one solve: the poses of frames [first, end) (frame 0 is always held)
// and the landmarks seen from them; every other pose and landmark is held where it is, and
// the factors of frames from `end` on are left out.
struct Window {
  std::size_t first = 1, end = 1;
  std::vector<std::size_t> landmarks;  // problem landmarks, increasing
  bool held(std::size_t f) const { return f < first || f >= end; }
  Eigen::Index col(std::size_t f) const { return static_cast<Eigen::Index>(3 * (f - first)); }
};

// The objective at (poses, points) of a window: the factors of its landmarks from its frames
// and those before it, and the odometry steps into and within it (every factor when the window
// is the whole run). The frames after it are not refined yet: their factors wait for theirs.
double cost(const Problem& P, const Window& w, const std::vector<Pose2>& poses,
            const std::vector<Eigen::Vector3d>& pts, std::size_t* outliers) {
  const double k = P.o.huber_k, isig = 1.0 / P.o.pixel_sigma_px;
  const double ip = 1.0 / P.o.landmark_prior_sigma_m;
  double c = 0.0;
  std::size_t out = 0;
  for (const std::size_t j : w.landmarks) {
    for (const auto& [f, uv] : P.obs[j]) {
      if (f >= w.end) continue;  // a frame after the window: not refined yet
      Eigen::Vector2d pr;
      double r2;
      if (!projectWorldPoint(P.cam, P.mount, poses[f], pts[j], &pr)) {
        r2 = 100.0 * k * k;  // behind the camera: an outlier at 10 sigma
      } else {
        r2 = ((uv - pr) * isig).squaredNorm();
      }
      if (r2 > k * k) ++out;
      c += huberCost(r2, k);
    }
    c += 0.5 * ((pts[j] - P.prior[j]) * ip).squaredNorm();
  }
  for (std::size_t s = w.first - 1; s + 1 < w.end; ++s) {
    Eigen::Vector3d r = fsrIncrement(poses[s], poses[s + 1]) - P.odoInc[s];
    r.z() = wrapPi(r.z());
    c += 0.5 * r.cwiseQuotient(P.odoSigma[s]).squaredNorm();
  }
  if (outliers) *outliers = out;
  return c;
}

// The bundle adjustment as a Levenberg-Marquardt problem: the normal equations with the
// landmarks eliminated (Schur complement), the reduced pose system solved by sparse LDLT.
class BundleProblem final : public LmProblem {
 public:
  BundleProblem(const Problem& P, const Window& w, std::vector<Pose2> p,
                std::vector<Eigen::Vector3d> x)
      : poses(std::move(p)), pts(std::move(x)), P_(P), w_(w), K_(poses.size()),
        np_(3 * (w.end - w.first)) {}

  double Cost() override { return cost(P_, w_, poses, pts, nullptr); }
  void Linearize() override;
  bool SolveDamped(double lambda) override;
  double CandidateCost() override { return cost(P_, w_, candPoses_, candPts_, nullptr); }
  void Accept() override {
    poses = std::move(candPoses_);
    pts = std::move(candPts_);
  }

  std::vector<Pose2> poses;
  std::vector<Eigen::Vector3d> pts;

 private:
  struct LmBlock {
    Eigen::Matrix3d Hll;  // undamped, the prior included
    Eigen::Vector3d gl;
    std::vector<std::pair<std::size_t, Eigen::Matrix3d>> Hpl;  // (frame, Jp^T W Jl)
  };
  std::uint64_t key(std::size_t a, std::size_t b) const {
    return static_cast<std::uint64_t>(a) * K_ + b;
  }
  static void addBlock(std::unordered_map<std::uint64_t, Eigen::Matrix3d>& H, std::uint64_t kk,
                       const Eigen::Matrix3d& B) {
    auto ins = H.emplace(kk, B);
    if (!ins.second) ins.first->second += B;
  }

  const Problem& P_;
  const Window& w_;
  const std::size_t K_, np_;  // frames; pose unknowns
  // The linearization: pose blocks keyed by (row frame, column frame), frames from 1.
  std::unordered_map<std::uint64_t, Eigen::Matrix3d> Hpp_;
  Eigen::VectorXd gp_;
  std::vector<LmBlock> L_;
  std::vector<Pose2> candPoses_;
  std::vector<Eigen::Vector3d> candPts_;
};

void BundleProblem::Linearize() {
  // Normal equations at the current estimate: H dx = g (g = -J^T W r).
  const double k = P_.o.huber_k, isig = 1.0 / P_.o.pixel_sigma_px, isig2 = isig * isig;
  const double ip2 = 1.0 / (P_.o.landmark_prior_sigma_m * P_.o.landmark_prior_sigma_m);
  Hpp_.clear();
  gp_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(np_));
  auto addPose = [&](std::size_t a, std::size_t b, const Eigen::Matrix3d& B) {
    if (w_.held(a) || w_.held(b)) return;
    addBlock(Hpp_, key(a, b), B);
  };
  auto addG = [&](std::size_t a, const Eigen::Vector3d& v) {
    if (w_.held(a)) return;
    gp_.segment<3>(w_.col(a)) += v;
  };
  for (std::size_t s = w_.first - 1; s + 1 < w_.end; ++s) {
    Eigen::Matrix3d Ja, Jb;
    Eigen::Vector3d r = fsrIncrement(poses[s], poses[s + 1], &Ja, &Jb) - P_.odoInc[s];
    r.z() = wrapPi(r.z());
    const Eigen::Vector3d w = P_.odoSigma[s].cwiseInverse().cwiseAbs2();
    const Eigen::Matrix3d W = w.asDiagonal();
    addPose(s, s, Ja.transpose() * W * Ja);
    addPose(s, s + 1, Ja.transpose() * W * Jb);
    addPose(s + 1, s, Jb.transpose() * W * Ja);
    addPose(s + 1, s + 1, Jb.transpose() * W * Jb);
    addG(s, -Ja.transpose() * W * r);
    addG(s + 1, -Jb.transpose() * W * r);
  }
  L_.assign(w_.landmarks.size(), LmBlock{});
  for (std::size_t q = 0; q < w_.landmarks.size(); ++q) {
    const std::size_t j = w_.landmarks[q];
    Eigen::Matrix3d Hll = ip2 * Eigen::Matrix3d::Identity();
    Eigen::Vector3d gl = -ip2 * (pts[j] - P_.prior[j]);
    for (const auto& [f, uv] : P_.obs[j]) {
      if (f >= w_.end) continue;  // a frame after the window: not refined yet
      Eigen::Vector2d pr;
      Mat23 Jp, Jl;
      if (!projectWorldPoint(P_.cam, P_.mount, poses[f], pts[j], &pr, &Jp, &Jl)) continue;
      const Eigen::Vector2d e = uv - pr;  // the residual (projected - measured) is -e
      const double r = e.norm() * isig;
      const double w = (r <= k ? 1.0 : k / r) * isig2;  // Huber IRLS weight
      addPose(f, f, w * Jp.transpose() * Jp);
      addG(f, w * Jp.transpose() * e);
      Hll += w * Jl.transpose() * Jl;
      gl += w * Jl.transpose() * e;
      if (w_.held(f)) continue;
      const Eigen::Matrix3d B = w * Jp.transpose() * Jl;
      auto& hpl = L_[q].Hpl;
      if (!hpl.empty() && hpl.back().first == f)
        hpl.back().second += B;  // the same frame twice in a row
      else
        hpl.emplace_back(f, B);
    }
    L_[q].Hll = Hll;
    L_[q].gl = gl;
  }
}

bool BundleProblem::SolveDamped(double lambda) {
  // Landmarks eliminated into the pose system (Schur complement), each with its damped block.
  std::vector<Eigen::Matrix3d> Hll_inv(L_.size());
  Eigen::VectorXd rhs = gp_;
  for (std::size_t j = 0; j < L_.size(); ++j) {
    Eigen::Matrix3d Hll = L_[j].Hll;
    Hll.diagonal() *= 1.0 + lambda;
    Hll_inv[j] = Hll.inverse();
  }
  Eigen::VectorXd dp;
  if (w_.end - w_.first > P_.o.max_sparse_frames) {
    // Many frames: a revisited scene couples most of them, and a dense Cholesky factorization
    // (blocked) is then much faster than the sparse one. Lower triangle only.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(np_),
                                              static_cast<Eigen::Index>(np_));
    for (const auto& [kk, B] : Hpp_) {
      const std::size_t a = static_cast<std::size_t>(kk / K_), b = static_cast<std::size_t>(kk % K_);
      if (a >= b) A.block<3, 3>(w_.col(a), w_.col(b)) += B;
    }
    for (std::size_t j = 0; j < L_.size(); ++j)
      for (const auto& [fa, Ba] : L_[j].Hpl) {
        const Eigen::Matrix3d BaHi = Ba * Hll_inv[j];
        rhs.segment<3>(w_.col(fa)) -= BaHi * L_[j].gl;
        for (const auto& [fb, Bb] : L_[j].Hpl)
          if (fa >= fb) A.block<3, 3>(w_.col(fa), w_.col(fb)).noalias() -= BaHi * Bb.transpose();
      }
    A.diagonal() = A.diagonal() * (1.0 + lambda) + Eigen::VectorXd::Constant(A.rows(), 1e-9);
    const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt(A);
    if (llt.info() != Eigen::Success) return false;
    dp = llt.solve(rhs);
  } else {
    std::unordered_map<std::uint64_t, Eigen::Matrix3d> S = Hpp_;
    for (std::size_t j = 0; j < L_.size(); ++j)
      for (const auto& [fa, Ba] : L_[j].Hpl) {
        const Eigen::Matrix3d BaHi = Ba * Hll_inv[j];
        rhs.segment<3>(w_.col(fa)) -= BaHi * L_[j].gl;
        for (const auto& [fb, Bb] : L_[j].Hpl) addBlock(S, key(fa, fb), -BaHi * Bb.transpose());
      }
    // Damping, then the sparse reduced system (frames co-visible through a landmark couple).
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(9 * S.size());
    for (const auto& [kk, B] : S) {
      const std::size_t a = static_cast<std::size_t>(kk / K_), b = static_cast<std::size_t>(kk % K_);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          double v = B(r, c);
          if (a == b && r == c) v = v * (1.0 + lambda) + 1e-9;
          trip.emplace_back(static_cast<int>(w_.col(a)) + r, static_cast<int>(w_.col(b)) + c, v);
        }
    }
    Eigen::SparseMatrix<double> A(static_cast<Eigen::Index>(np_), static_cast<Eigen::Index>(np_));
    A.setFromTriplets(trip.begin(), trip.end());
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    if (ldlt.info() != Eigen::Success) return false;
    dp = ldlt.solve(rhs);
    if (ldlt.info() != Eigen::Success) return false;
  }
  if (!dp.allFinite()) return false;
  candPoses_ = poses;
  for (std::size_t q = w_.first; q < w_.end; ++q) {
    const auto i = w_.col(q);
    candPoses_[q].x += dp(i);
    candPoses_[q].y += dp(i + 1);
    candPoses_[q].beta = wrapTwoPi(candPoses_[q].beta + dp(i + 2));
  }
  candPts_ = pts;
  for (std::size_t q = 0; q < L_.size(); ++q) {
    Eigen::Vector3d g = L_[q].gl;
    for (const auto& [f, B] : L_[q].Hpl) g -= B.transpose() * dp.segment<3>(w_.col(f));
    candPts_[w_.landmarks[q]] += Hll_inv[q] * g;
  }
  return true;
}

// After a window [.., end) whose last frame moved from `lastStart` to poses[end - 1]: moves
// the frames from `end` on and the landmarks first seen there (none of them refined yet) by
// the same rigid motion of the plane, so the next window starts where this one left the path
// instead of with a jump at its first unrefined frame. Kept only when it lowers the whole
// objective (all: the whole run's window); returns whether it was kept.
bool carryForward(const Problem& P, const Window& all, const Pose2& lastStart, std::size_t end,
                  const std::vector<std::pair<std::size_t, std::size_t>>& seen,
                  std::vector<Pose2>* poses, std::vector<Eigen::Vector3d>* pts) {
  const Pose2& to = (*poses)[end - 1];
  const double dBeta = wrapPi(to.beta - lastStart.beta);
  if (to == lastStart) return false;
  const double c = std::cos(dBeta), s = std::sin(dBeta);
  auto move = [&](double* x, double* y) {
    const double dx = *x - lastStart.x, dy = *y - lastStart.y;
    *x = to.x + c * dx - s * dy;
    *y = to.y + s * dx + c * dy;
  };
  std::vector<Pose2> movedPoses = *poses;
  std::vector<Eigen::Vector3d> movedPts = *pts;
  for (std::size_t f = end; f < movedPoses.size(); ++f) {
    move(&movedPoses[f].x, &movedPoses[f].y);
    movedPoses[f].beta = wrapTwoPi(movedPoses[f].beta + dBeta);
  }
  for (std::size_t j = 0; j < movedPts.size(); ++j)
    if (seen[j].first >= end) move(&movedPts[j].x(), &movedPts[j].y());
  if (!(cost(P, all, movedPoses, movedPts, nullptr) < cost(P, all, *poses, *pts, nullptr)))
    return false;
  *poses = std::move(movedPoses);
  *pts = std::move(movedPts);
  return true;
}

}  // namespace

SlamRefineSummary refineSlam(const std::vector<TimedPose>& path, const std::vector<Pose2>& odometry,
                             const std::vector<SlamLandmark>& map,
                             const std::vector<SlamObservation>& observations,
                             const PinholeCamera& cam, const CameraMount& mount,
                             const MotionOptions& motion, const SlamRefineOptions& o,
                             const SlamRefineProgress& progress) {
  std::string why;
  if (!o.IsValid(&why)) throw Error("slam refine: " + why);
  if (path.size() != odometry.size())
    throw Error("slam refine: " + std::to_string(path.size()) + " path poses but " +
                std::to_string(odometry.size()) + " odometry poses");
  SlamRefineSummary out;
  out.path = path;
  out.map = map;
  const std::size_t K = path.size();
  if (K < 2) {
    out.termination = "converged";
    return out;
  }
  Problem P{cam, mount, o, {}, {}, {}, {}};
  for (std::size_t s = 0; s + 1 < K; ++s) {
    const Eigen::Vector3d d = fsrIncrement(odometry[s], odometry[s + 1]);
    P.odoInc.push_back(d);
    const double sSide = std::max(motion.alpha_side * std::fabs(d.x()), o.odometry_floor_m);
    const double sFor = std::max(motion.alpha_for * std::fabs(d.y()), o.odometry_floor_m);
    const double sRot = std::max(std::hypot(motion.alpha_rot * std::fabs(d.z()),
                                            motion.alpha_rot_for * std::fabs(d.y())),
                                 o.odometry_floor_rad);
    P.odoSigma.emplace_back(sSide, sFor, sRot);
  }
  // Landmarks by id; factors grouped per landmark.
  std::unordered_map<int, std::size_t> byId;
  for (std::size_t j = 0; j < map.size(); ++j) byId.emplace(map[j].id, j);
  std::vector<std::vector<std::pair<std::size_t, Eigen::Vector2d>>> perMap(map.size());
  for (const SlamObservation& z : observations) {
    if (z.frame >= K)
      throw Error("slam refine: an observation of landmark " + std::to_string(z.landmark_id) +
                  " names frame " + std::to_string(z.frame) + " of a " + std::to_string(K) +
                  "-frame path");
    if (!z.uv.allFinite()) continue;
    const auto it = byId.find(z.landmark_id);
    if (it != byId.end()) perMap[it->second].emplace_back(z.frame, z.uv);
  }
  std::vector<std::size_t> lmIndex;  // problem landmark -> map index
  std::vector<Eigen::Vector3d> pts;
  for (std::size_t j = 0; j < map.size(); ++j) {
    if (static_cast<int>(perMap[j].size()) < o.min_observations || !map[j].mean.allFinite())
      continue;
    lmIndex.push_back(j);
    pts.push_back(map[j].mean);
    P.prior.push_back(map[j].mean);
    out.observations += perMap[j].size();
    P.obs.push_back(std::move(perMap[j]));
  }
  out.landmarks_refined = pts.size();
  std::vector<Pose2> poses(K);
  for (std::size_t k = 0; k < K; ++k) poses[k] = path[k].pose;
  const std::vector<Pose2> initialPoses = poses;

  // One solve over the whole run, or (longer runs) windows of max_window_frames frames, each
  // overlapping the one before by a quarter, from the first frame to the last.
  Window all{1, K, {}};
  for (std::size_t j = 0; j < pts.size(); ++j) all.landmarks.push_back(j);
  out.initial_cost = cost(P, all, poses, pts, nullptr);
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  const std::size_t W = o.max_window_frames;
  for (std::size_t a = 1;;) {
    const std::size_t b = std::min(K, a + W);
    spans.emplace_back(a, b);
    if (b == K) break;
    a = b - W / 4;
  }
  // Each landmark's first and last frame, for the windows' landmarks.
  std::vector<std::pair<std::size_t, std::size_t>> seen(pts.size(), {K, 0});
  for (std::size_t j = 0; j < pts.size(); ++j)
    for (const auto& fz : P.obs[j])
      seen[j] = {std::min(seen[j].first, fz.first), std::max(seen[j].second, fz.first)};
  out.windows = spans.size();
  out.termination = "converged";
  for (std::size_t i = 0; i < spans.size(); ++i) {
    Window w{spans[i].first, spans[i].second, {}};
    if (spans.size() == 1) {
      w.landmarks = all.landmarks;
    } else {
      // Landmarks with a sighting in the window (the first window owns frame 0's).
      const std::size_t lo = i == 0 ? 0 : w.first;
      for (std::size_t j = 0; j < pts.size(); ++j) {
        if (seen[j].second < lo || seen[j].first >= w.end) continue;
        bool in = false;
        for (const auto& fz : P.obs[j]) in = in || (fz.first >= lo && fz.first < w.end);
        if (in) w.landmarks.push_back(j);
      }
    }
    const Pose2 lastStart = poses[w.end - 1];  // the window's last frame before its solve
    BundleProblem bp(P, w, std::move(poses), std::move(pts));
    LmOptions lo;
    lo.max_iterations = o.max_iterations;
    lo.function_tolerance = o.relative_tolerance;
    SlamRefineIteration info;
    info.window = i;
    info.windows = spans.size();
    info.first_frame = w.first;
    info.end_frame = w.end;
    LmCallback cb;
    if (progress)
      cb = [&](const LmIteration& it) {
        static_cast<LmIteration&>(info) = it;
        return progress(info);
      };
    const LmSummary lm = solveLevenbergMarquardt(lo, bp, cb);
    poses = std::move(bp.poses);
    pts = std::move(bp.pts);
    out.iterations += lm.iterations;
    out.steps_kept += lm.steps_kept;
    if (w.end < K && carryForward(P, all, lastStart, w.end, seen, &poses, &pts))
      ++out.windows_carried;
    if (lm.termination == LmTermination::kAborted) {
      out.termination = toString(lm.termination);
      break;
    }
    if (lm.termination != LmTermination::kConverged && out.termination == "converged")
      out.termination = toString(lm.termination);
  }
  const double k = o.huber_k, isig = 1.0 / o.pixel_sigma_px, isig2 = isig * isig;
  const double ip2 = 1.0 / (o.landmark_prior_sigma_m * o.landmark_prior_sigma_m);
  out.final_cost = cost(P, all, poses, pts, &out.outliers);
  if (out.final_cost > out.initial_cost) {
    // A window leaves out the factors of the frames after it, so the whole objective can rise
    // where the later windows do not make up for it (few iterations): never hand back an
    // estimate the objective rates worse than the filter's.
    std::ostringstream m;
    m << "kept the filter's estimate: the refinement raised the objective from "
      << out.initial_cost << " to " << out.final_cost;
    out.note = m.str();
    out.final_cost = cost(P, all, initialPoses, P.prior, &out.outliers);
    return out;
  }
  for (std::size_t q = 0; q < K; ++q) out.path[q].pose = poses[q];
  // Covariances given the refined poses.
  for (std::size_t j = 0; j < pts.size(); ++j) {
    Eigen::Matrix3d Hll = ip2 * Eigen::Matrix3d::Identity();
    for (const auto& [f, uv] : P.obs[j]) {
      Eigen::Vector2d pr;
      Mat23 Jl;
      if (!projectWorldPoint(cam, mount, poses[f], pts[j], &pr, nullptr, &Jl)) continue;
      const double r = (uv - pr).norm() * isig;
      Hll += (r <= k ? 1.0 : k / r) * isig2 * Jl.transpose() * Jl;
    }
    SlamLandmark& l = out.map[lmIndex[j]];
    l.mean = pts[j];
    const Eigen::Matrix3d C = Hll.inverse();
    l.cov = 0.5 * (C + C.transpose());
  }
  return out;
}

void appendSlamObservations(const SlamFrameResult& f, std::vector<SlamObservation>* out) {
  for (const SlamPair& q : f.pairs) {
    if (q.landmark_id < 0) continue;
    if (q.kind != SlamPair::Landmark && q.kind != SlamPair::Candidate &&
        q.kind != SlamPair::NewCandidate)
      continue;
    out->push_back({f.frame, q.landmark_id, q.measured_px});
  }
}

SlamRefineSummary refineSlamRun(const Dataset& d, const ParamSet& p, const SlamRunSummary& run,
                                const std::vector<SlamObservation>& observations,
                                const SlamRefineProgress& progress) {
  if (!d.camera()) throw Error("slam refine: the log has no camera");
  if (run.best_path.size() != d.size())
    throw Error("slam refine: the run's path has " + std::to_string(run.best_path.size()) +
                " poses, the log " + std::to_string(d.size()) + " frames");
  const SlamOptions so = SlamOptions::fromParams(p);
  std::vector<double> times;
  std::vector<Pose2> odom;
  for (std::size_t k = 0; k < d.size(); ++k) {
    times.push_back(d.frame(k).t);
    odom.push_back(d.frame(k).odometry);
  }
  std::vector<Pose2> chain(d.size());
  Pose2 prev = interpolateOdometry(times, odom, times[0] - so.slam_odom_delay_s);
  chain[0] = prev;
  for (std::size_t k = 1; k < d.size(); ++k) {
    const Pose2 cur = interpolateOdometry(times, odom, times[k] - so.slam_odom_delay_s);
    const Pose2 target =
        odometryTarget(prev, cur, nullptr, so.slam_odom_scale_for, so.slam_odom_scale_rot);
    const Eigen::Vector3d inc = fsrIncrement(prev, target);
    chain[k] = chain[k - 1].compose(inc.x(), inc.y(), inc.z());
    prev = cur;
  }
  SlamRefineOptions o;
  o.pixel_sigma_px = so.slam_pixel_sigma;
  o.max_iterations = so.slam_refine_iterations;
  return refineSlam(run.best_path, chain, run.map, observations, *d.camera(), d.mount(),
                    MotionOptions::fromParams(p), o, progress);
}

}  // namespace monoscope
