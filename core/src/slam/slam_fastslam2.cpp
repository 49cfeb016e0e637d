// FastSLAM 2.0's measurement-informed proposal on bearing logs (slam_filter.h; Montemerlo et
// al., IJCAI 2003). The camera logs' version is proposeFastSlam2Pixels (slam_camera.cpp).
#include "slam_updates.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "monoscope/error.h"
#include "slam_math.h"

namespace monoscope {

using slam_detail::kLog2Pi;
using slam_detail::rot2;

SlamFilter::Fs2Prior SlamFilter::fs2Prior() {
  const std::size_t n = s_.poses.size();
  if (s_.anchor.size() != n) s_.anchor = s_.poses;  // e.g. a state from before the option
  // The increments since the anchors, in each anchor's frame: same odometry for every particle,
  // so their mean is the prediction and their covariance the accumulated motion noise.
  std::vector<Eigen::Vector3d> d(n);
  Fs2Prior pr;
  pr.mean.setZero();
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2& a = s_.anchor[i];
    const Pose2& p = s_.poses[i];
    const Eigen::Vector2d dl = rot2(-a.beta) * Eigen::Vector2d(p.x - a.x, p.y - a.y);
    d[i] = Eigen::Vector3d(dl.x(), dl.y(), wrapPi(p.beta - a.beta));
    pr.mean += d[i] / static_cast<double>(n);
  }
  pr.C.setZero();
  for (std::size_t i = 0; i < n; ++i) pr.C += (d[i] - pr.mean) * (d[i] - pr.mean).transpose();
  pr.C /= static_cast<double>(std::max<std::size_t>(1, n - 1));
  pr.C.diagonal() += Eigen::Vector3d(1e-10, 1e-10, 1e-12);  // keeps it positive definite
  return pr;
}

void SlamFilter::fs2PriorOf(std::size_t i, const Fs2Prior& pr, Pose2* mu,
                            Eigen::Matrix3d* Sigma) const {
  const Pose2& a = s_.anchor[i];
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T.topLeftCorner<2, 2>() = rot2(a.beta);
  const Eigen::Vector2d xy = Eigen::Vector2d(a.x, a.y) + T.topLeftCorner<2, 2>() * pr.mean.head<2>();
  *mu = Pose2{xy.x(), xy.y(), wrapTwoPi(a.beta + pr.mean.z())};
  *Sigma = T * pr.C * T.transpose();
}

void SlamFilter::fs2Sample(std::size_t i, Pose2 mu, const Eigen::Matrix3d& Sigma, double logw) {
  const Eigen::LLT<Eigen::Matrix3d> llt(Sigma);
  const double g0 = s_.rng.gaussian(1.0), g1 = s_.rng.gaussian(1.0), g2 = s_.rng.gaussian(1.0);
  if (llt.info() == Eigen::Success) {
    const Eigen::Vector3d dv = llt.matrixL() * Eigen::Vector3d(g0, g1, g2);
    mu.x += dv.x();
    mu.y += dv.y();
    mu.beta = wrapTwoPi(mu.beta + dv.z());
  }
  s_.poses[i] = mu;
  s_.logw[i] += logw;
}

void SlamBearingUpdate::proposeFastSlam2(const std::vector<std::pair<double, int>>& z,
                                  const std::vector<std::size_t>& known, const BearingSensor& s) {
  const std::size_t n = s_.poses.size();
  const Fs2Prior pr = fs2Prior();
  const double sig2 = o_.slam_bearing_sigma * o_.slam_bearing_sigma;
  const double wOut = o_.slam_outlier_weight;
  const double uniform = wOut / (2.0 * s.fov_half_rad);
  for (std::size_t i = 0; i < n; ++i) {
    Pose2 mu;
    Eigen::Matrix3d Sigma;
    fs2PriorOf(i, pr, &mu, &Sigma);
    double logw = 0.0;
    for (std::size_t j : known) {
      const SlamLandmark* L = s_.maps[i].find(z[j].second);
      if (!L) continue;  // per-particle candidates: not mapped in this particle yet
      Eigen::RowVector3d Hx;
      Eigen::RowVector2d Hm;
      const double pred = s.bearing(mu, L->mean.head<2>(), &Hx, &Hm);
      const double e = wrapPi(z[j].first - pred);
      const Eigen::Matrix2d P = L->cov.topLeftCorner<2, 2>();
      const double HSH = (Hx * Sigma * Hx.transpose())(0, 0) + (Hm * P * Hm.transpose())(0, 0);
      const double Sz = HSH + sig2;
      const double chi = e * e / Sz;
      const double Sw = HSH + weightSig2();
      logw += std::log((1.0 - wOut) * std::exp(-0.5 * (e * e / Sw + kLog2Pi + std::log(Sw))) +
                       uniform);
      if (chi > o_.slam_gate_chi2) continue;
      const Eigen::Vector3d K = Sigma * Hx.transpose() / Sz;
      mu.x += K.x() * e;
      mu.y += K.y() * e;
      mu.beta = wrapTwoPi(mu.beta + K.z() * e);
      Sigma = (Eigen::Matrix3d::Identity() - K * Hx) * Sigma;
      Sigma = 0.5 * (Sigma + Sigma.transpose());
    }
    fs2Sample(i, mu, Sigma, logw);
  }
}

}  // namespace monoscope
