#include "monoscope/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "dataset/readers_common.h"
#include "dataset/text_table.h"
#include "monoscope/atomic_file.h"
#include "monoscope/error.h"

namespace monoscope {

ParamModule EvaluationOptions::paramModule() {
  return {"evaluation", "Evaluation",
          MONOSCOPE_PARAM_DEFS(MONOSCOPE_EVALUATION_PARAMS, "evaluation"), {}};
}

EvaluationOptions EvaluationOptions::fromParams(const ParamSet& p_) {
  EvaluationOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_EVALUATION_PARAMS)
  return o_;
}

bool EvaluationOptions::IsValid(std::string* why_) const {
  const EvaluationOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_EVALUATION_PARAMS)
  return true;
}

std::vector<PosePair> associate(const std::vector<TimedPose>& gt, const std::vector<TimedPose>& est,
                                const EvaluationOptions& o) {
  std::vector<PosePair> out;
  if (gt.empty()) return out;
  for (std::size_t i = 1; i < gt.size(); ++i)
    if (!(gt[i].t >= gt[i - 1].t))
      throw Error("evaluation: ground-truth time " + std::to_string(gt[i].t) + " at pose " +
                  std::to_string(i) + " goes backwards (the ground truth must be sorted by time)");
  for (const TimedPose& e : est) {
    std::optional<Pose2> g;
    if (o.eval_interpolate) g = detail::interpolatePose(gt, e.t, o.eval_max_gap_s);
    if (!g) {
      auto it = std::lower_bound(gt.begin(), gt.end(), e.t,
                                 [](const TimedPose& p, double v) { return p.t < v; });
      const TimedPose* best = nullptr;
      if (it != gt.end()) best = &*it;
      if (it != gt.begin() && (!best || std::fabs((it - 1)->t - e.t) < std::fabs(best->t - e.t)))
        best = &*(it - 1);
      if (best && std::fabs(best->t - e.t) <= o.eval_max_time_diff_s) g = best->pose;
    }
    if (g) out.push_back({e.t, *g, e.pose});
  }
  return out;
}

namespace {

ErrorStats stats(std::vector<double> v) {
  ErrorStats s;
  if (v.empty()) return s;
  double sum = 0, sq = 0;
  for (double x : v) {
    sum += x;
    sq += x * x;
    s.max = std::max(s.max, x);
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sq / n);
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return s;
}

// Relative motion a -> b in a's frame: (dx, dy) rotated by -beta_a, and the rotation.
Eigen::Vector3d relative(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.beta), s = std::sin(a.beta);
  const double dx = b.x - a.x, dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, wrapPi(b.beta - a.beta)};
}

}  // namespace

void alignSe2(const std::vector<PosePair>& pairs, double* rotation_rad, Eigen::Vector2d* translation_m) {
  if (pairs.size() < 2) throw Error("alignment: needs at least 2 pose pairs");
  Eigen::MatrixXd src(2, static_cast<Eigen::Index>(pairs.size())), dst(2, static_cast<Eigen::Index>(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) << pairs[i].est.x, pairs[i].est.y;
    dst.col(static_cast<Eigen::Index>(i)) << pairs[i].gt.x, pairs[i].gt.y;
  }
  const Eigen::MatrixXd T = Eigen::umeyama(src, dst, false);
  *rotation_rad = std::atan2(T(1, 0), T(0, 0));
  *translation_m = T.block<2, 1>(0, 2);
}

Pose2 applySe2(const Pose2& p, double r, const Eigen::Vector2d& t) {
  const double c = std::cos(r), s = std::sin(r);
  return {c * p.x - s * p.y + t.x(), s * p.x + c * p.y + t.y(), wrapTwoPi(p.beta + r)};
}

EvaluationResult evaluateTrajectory(const std::vector<TimedPose>& gt,
                                    const std::vector<TimedPose>& est, const EvaluationOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  EvaluationResult r;
  r.gt_poses = gt.size();
  r.est_poses = est.size();
  const std::vector<PosePair> pairs = associate(gt, est, o);
  r.matched = pairs.size();
  if (pairs.size() < 2)
    throw Error("evaluation: only " + std::to_string(pairs.size()) + " of " +
                std::to_string(est.size()) +
                " estimated poses could be paired with the ground truth in time (check the time "
                "bases, eval_max_time_diff_s and eval_max_gap_s)");
  alignSe2(pairs, &r.align_rotation_rad, &r.align_translation_m);
  std::vector<double> e, ea, h, ha;
  for (const PosePair& p : pairs) {
    const Pose2 a = applySe2(p.est, r.align_rotation_rad, r.align_translation_m);
    r.t.push_back(p.t);
    e.push_back(std::hypot(p.est.x - p.gt.x, p.est.y - p.gt.y));
    ea.push_back(std::hypot(a.x - p.gt.x, a.y - p.gt.y));
    h.push_back(std::fabs(wrapPi(p.est.beta - p.gt.beta)));
    ha.push_back(std::fabs(wrapPi(a.beta - p.gt.beta)));
  }
  r.error_m = e;
  r.error_aligned_m = ea;
  r.ate_m = stats(e);
  r.ate_aligned_m = stats(ea);
  r.heading_rad = stats(h);
  r.heading_aligned_rad = stats(ha);

  // Path length along the ground truth at the pairs.
  std::vector<double> cum(pairs.size(), 0.0);
  for (std::size_t i = 1; i < pairs.size(); ++i)
    cum[i] = cum[i - 1] + std::hypot(pairs[i].gt.x - pairs[i - 1].gt.x, pairs[i].gt.y - pairs[i - 1].gt.y);
  r.gt_length_m = cum.back();
  r.rpe_delta_m = o.eval_rpe_delta_m;
  std::vector<double> rt, rr;
  std::size_t j = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < pairs.size() && cum[j] - cum[i] < o.eval_rpe_delta_m) ++j;
    if (j >= pairs.size()) break;
    const double d = cum[j] - cum[i];
    const Eigen::Vector3d g = relative(pairs[i].gt, pairs[j].gt);
    const Eigen::Vector3d s = relative(pairs[i].est, pairs[j].est);
    // E = G^-1 S: translation R_g^T (t_s - t_g), rotation s_rot - g_rot.
    const double c = std::cos(g.z()), sn = std::sin(g.z());
    const double ex = c * (s.x() - g.x()) + sn * (s.y() - g.y());
    const double ey = -sn * (s.x() - g.x()) + c * (s.y() - g.y());
    rt.push_back(std::hypot(ex, ey) / d);
    rr.push_back(std::fabs(wrapPi(s.z() - g.z())) / d);
  }
  r.rpe_segments = rt.size();
  r.rpe_trans_m_per_m = stats(rt);
  r.rpe_rot_rad_per_m = stats(rr);
  return r;
}

// ---------------------------------------------------------------- files

void writeTumTrajectory(const std::string& path, const std::vector<TimedPose>& poses) {
  AtomicFile file(path);
  std::FILE* f = file.get();
  std::fprintf(f, "# monoscope trajectory, TUM format: t x y z qx qy qz qw (yaw = beta + pi/2)\n");
  for (const auto& p : poses) {
    const double th = thetaFromBeta(p.pose.beta);
    std::fprintf(f, "%.9f %.9g %.9g 0 0 0 %.12g %.12g\n", p.t, p.pose.x, p.pose.y,
                 std::sin(0.5 * th), std::cos(0.5 * th));
  }
  file.commit();
}

void writeKittiTrajectory(const std::string& path, const std::vector<TimedPose>& poses) {
  AtomicFile file(path);
  std::FILE* f = file.get();
  for (const auto& p : poses) {
    const double th = thetaFromBeta(p.pose.beta), c = std::cos(th), s = std::sin(th);
    std::fprintf(f, "%.12g %.12g 0 %.9g %.12g %.12g 0 %.9g 0 0 1 0\n", c, -s, p.pose.x, s, c,
                 p.pose.y);
  }
  file.commit();
}

std::vector<TimedPose> readTrajectory(const std::string& path) {
  detail::TextTableOptions to;
  to.min_fields = 4;
  to.max_fields = 12;
  to.strict = true;
  std::vector<TimedPose> out;
  std::size_t cols = 0;
  long firstLine = 0;
  double prevT = 0;
  long prevLine = 0;
  for (const auto& r : detail::readTextTable(path, to, nullptr)) {
    const std::size_t n = r.fields.size();
    if (r.unterminated && cols != 0 && n < cols)
      throw Error(fileLineMessage(path, r.line,
                                  "truncated last line (" + std::to_string(n) + " of " +
                                      std::to_string(cols) + " fields, no final newline): refused"));
    if (n != 4 && n != 8 && n != 12)
      throw Error(fileLineMessage(path, r.line,
                                  "malformed line: " + std::to_string(n) +
                                      " fields; expected 8 (TUM), 4 (t x y beta) or 12 (KITTI)"));
    if (cols == 0) {
      cols = n;
      firstLine = r.line;
    } else if (n != cols) {
      throw Error(fileLineMessage(path, r.line,
                                  std::to_string(n) + " fields, but line " +
                                      std::to_string(firstLine) + " has " + std::to_string(cols)));
    }
    double v[12];
    for (std::size_t i = 0; i < n; ++i) v[i] = detail::fieldNumber(path, r, i, "value");
    TimedPose p;
    if (n == 4) {
      p.t = v[0];
      p.pose = Pose2(v[1], v[2], wrapTwoPi(v[3]));
    } else if (n == 8) {
      p.t = v[0];
      Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
      if (std::fabs(q.norm() - 1.0) > 1e-3)
        throw Error(fileLineMessage(path, r.line, "quaternion norm " + std::to_string(q.norm()) + " is not 1"));
      const Eigen::Vector3d xb = q.normalized() * Eigen::Vector3d::UnitX();
      if (std::hypot(xb.x(), xb.y()) < 1e-9)
        throw Error(fileLineMessage(path, r.line, "the body's x axis is vertical: no heading"));
      p.pose = Pose2(v[1], v[2], betaFromTheta(std::atan2(xb.y(), xb.x())));
    } else {
      p.t = static_cast<double>(out.size());
      if (std::hypot(v[0], v[4]) < 1e-9)
        throw Error(fileLineMessage(path, r.line, "the body's x axis is vertical: no heading"));
      p.pose = Pose2(v[3], v[7], betaFromTheta(std::atan2(v[4], v[0])));
    }
    detail::checkTimeOrder(path, r.line, p.t, prevT, prevLine, true);
    prevT = p.t;
    prevLine = r.line;
    out.push_back(p);
  }
  if (out.empty()) throw Error(path + ": no poses");
  return out;
}

}  // namespace monoscope
