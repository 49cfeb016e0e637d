// FastSLAM on camera logs: feature association, pixel updates, 3-D candidate rays (slam_updates.h;
// docs/slam.md, "Camera logs (the model)").
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "monoscope/error.h"
#include "slam_updates.h"
#include "slam_math.h"

namespace monoscope {

namespace {

using slam_detail::kLog2Pi;

// log N(e; 0, S) for a 2-D innovation; S symmetric positive definite (else -inf).
double logGauss2(const Eigen::Vector2d& e, const Eigen::Matrix2d& S, double* chi2) {
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  if (!(det > 0.0)) {
    if (chi2) *chi2 = std::numeric_limits<double>::infinity();
    return -std::numeric_limits<double>::infinity();
  }
  const Eigen::Matrix2d Si = (Eigen::Matrix2d() << S(1, 1), -S(0, 1), -S(1, 0), S(0, 0)).finished() / det;
  const double c = e.dot(Si * e);
  if (chi2) *chi2 = c;
  return -0.5 * (c + 2.0 * kLog2Pi + std::log(det));
}

Eigen::Matrix3d rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

bool nearImage(const PinholeCamera& cam, const Eigen::Vector2d& uv) {
  const double mu = 0.1 * cam.width, mv = 0.1 * cam.height;
  return uv.x() >= -mu && uv.y() >= -mv && uv.x() <= cam.width + mu && uv.y() <= cam.height + mv;
}

}  // namespace


SlamCandidate SlamCameraUpdate::makeCandidateRay(int id, const Eigen::Vector3d& origin,
                                           const Eigen::Vector3d& dir) const {
  SlamCandidate c;
  c.id = id;
  c.ray3d = true;
  c.origin3 = origin;
  c.dir3 = dir.normalized();
  c.origin = origin.head<2>();
  c.direction_rad = std::atan2(c.dir3.y(), c.dir3.x());
  setDepthHypotheses(hist_, &c);
  return c;
}

bool SlamCameraUpdate::updateCandidatePixel(SlamCandidate& c, const Eigen::Vector2d& z,
                                      const PinholeCamera& cam, const CameraMount& mount,
                                      const SlamEstimate& e) const {
  const double sig2 = o_.slam_pixel_sigma * o_.slam_pixel_sigma;
  const std::size_t H = c.depth_m.size();
  std::vector<double> lw(H, -std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < H; ++k) {
    if (c.pruned[k]) continue;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    if (!projectWorldPoint(cam, mount, e.mean, c.point(c.depth_m[k]), &uv, &J)) continue;
    const Eigen::Matrix2d S = J * e.cov * J.transpose() + sig2 * Eigen::Matrix2d::Identity();
    lw[k] = std::log(c.weight[k]) + logGauss2(z - uv, S, nullptr);
  }
  ++c.frames;
  c.missed = 0;
  return reweightHistogram(hist_, c, lw);
}


void SlamCameraUpdate::convertRay(const SlamCandidate& c, const PinholeCamera& cam,
                            const CameraMount& mount, const SlamEstimate& e) {
  const double depth = c.mean_depth_m;
  const double sd = c.sigma_depth_m;
  const Eigen::Vector3d mean = c.point(depth);
  const Eigen::Vector3d d = c.dir3;
  const double dist = (mean - mount.centre(e.mean)).norm();
  const double lat = std::max(c.mean_depth_m, dist) * o_.slam_pixel_sigma / cam.fx;
  const Eigen::Matrix3d C = sd * sd * d * d.transpose() +
                            lat * lat * (Eigen::Matrix3d::Identity() - d * d.transpose());
  const Eigen::Vector3d pe(e.mean.x, e.mean.y, 0.0);
  for (std::size_t i = 0; i < s_.poses.size(); ++i) {
    const Pose2& p = s_.poses[i];
    const Eigen::Matrix3d R = rotZ(wrapPi(p.beta - e.mean.beta));
    SlamLandmark L;
    L.id = c.id;
    L.mean = Eigen::Vector3d(p.x, p.y, 0.0) + R * (mean - pe);
    L.cov = R * C * R.transpose();
    L.observations = c.frames + 1;
    s_.maps[i].set(L);
  }
}

void SlamCameraUpdate::proposeFastSlam2Pixels(const std::vector<std::pair<int, Eigen::Vector2d>>& z,
                                        const PinholeCamera& cam, const CameraMount& mount) {
  const std::size_t n = s_.poses.size();
  const Fs2Prior pr = fs2Prior();
  const double sig2 = o_.slam_pixel_sigma * o_.slam_pixel_sigma;
  const double sw = o_.slam_weight_pixel_sigma > 0.0 ? o_.slam_weight_pixel_sigma : o_.slam_pixel_sigma;
  const Eigen::Matrix2d R2 = sig2 * Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d Rw = (sw * sw - sig2) * Eigen::Matrix2d::Identity();
  const double wOut = o_.slam_outlier_weight;
  const double area = std::max(1.0, static_cast<double>(cam.width) * cam.height);
  for (std::size_t i = 0; i < n; ++i) {
    Pose2 mu;
    Eigen::Matrix3d Sigma;
    fs2PriorOf(i, pr, &mu, &Sigma);
    double logw = 0.0;
    for (const auto& [id, uvz] : z) {
      const SlamLandmark* L = s_.maps[i].find(id);
      if (!L) continue;
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> Hx, Hm;
      if (!projectWorldPoint(cam, mount, mu, L->mean, &uv, &Hx, &Hm) || !nearImage(cam, uv)) {
        logw += std::log(std::max(wOut / area, 1e-300));
        continue;
      }
      const Eigen::Vector2d e = uvz - uv;
      const Eigen::Matrix2d Sz = Hx * Sigma * Hx.transpose() + Hm * L->cov * Hm.transpose() + R2;
      double chi = 0.0;
      logGauss2(e, Sz, &chi);
      const double lg = logGauss2(e, Sz + Rw, nullptr);
      logw += wOut > 0.0 ? std::log((1.0 - wOut) * std::exp(lg) + wOut / area) : lg;
      if (!(chi <= o_.slam_gate_chi2)) continue;
      const Eigen::Matrix<double, 3, 2> K = Sigma * Hx.transpose() * Sz.inverse();
      const Eigen::Vector3d dx = K * e;
      mu.x += dx.x();
      mu.y += dx.y();
      mu.beta = wrapTwoPi(mu.beta + dx.z());
      Sigma = (Eigen::Matrix3d::Identity() - K * Hx) * Sigma;
      Sigma = 0.5 * (Sigma + Sigma.transpose());
    }
    fs2Sample(i, mu, Sigma, logw);
  }
}

std::vector<SlamPair> SlamFilter::observeFeatures(const SlamFeatures& z, const PinholeCamera& cam,
                                                  const CameraMount& mount,
                                                  const MatchOptions& mo,
                                                  std::vector<int>* converged,
                                                  SlamMatchDetail* detail) {
  return SlamCameraUpdate(*this).observeFeatures(z, cam, mount, mo, converged, detail);
}

std::vector<SlamPair> SlamCameraUpdate::observeFeatures(const SlamFeatures& z, const PinholeCamera& cam,
                                                  const CameraMount& mount,
                                                  const MatchOptions& mo,
                                                  std::vector<int>* converged,
                                                  SlamMatchDetail* detail) {
  std::vector<SlamPair> pairs;
  if (detail) *detail = SlamMatchDetail();
  const std::size_t n = s_.poses.size();
  const int m = static_cast<int>(z.uv.size());
  if (n == 0) return pairs;
  if (z.descriptors.rows != m)
    throw Error("slam: " + std::to_string(m) + " feature positions but " +
                std::to_string(z.descriptors.rows) + " descriptor rows");
  const SlamEstimate est = estimate();
  const std::size_t best = bestParticle();
  const double sig2 = o_.slam_pixel_sigma * o_.slam_pixel_sigma;
  const Eigen::Matrix2d R2 = sig2 * Eigen::Matrix2d::Identity();
  const double sw = o_.slam_weight_pixel_sigma > 0.0 ? o_.slam_weight_pixel_sigma : o_.slam_pixel_sigma;
  const Eigen::Matrix2d Rw = sw * sw * Eigen::Matrix2d::Identity();

  // Rows: mapped landmarks in view, then candidates in view.
  MatchInput in;
  std::vector<int> rowId;
  std::vector<std::uint8_t> rowCand;
  std::vector<std::size_t> rowCi;  // candidate index
  auto appearanceOf = [&](int id) -> const SlamAppearance* {
    return id >= 0 && static_cast<std::size_t>(id) < s_.appearance.size()
               ? s_.appearance[static_cast<std::size_t>(id)].get()
               : nullptr;
  };
  s_.maps[best].forEach([&](const SlamLandmark& l) {
    if (!appearanceOf(l.id)) return;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> Jp, Jl;
    if (!projectWorldPoint(cam, mount, est.mean, l.mean, &uv, &Jp, &Jl) || !nearImage(cam, uv))
      return;
    in.predicted_px.push_back(uv);
    in.innovation_cov_px2.push_back(Jp * est.cov * Jp.transpose() + Jl * l.cov * Jl.transpose() +
                                    R2);
    rowId.push_back(l.id);
    rowCand.push_back(0);
    rowCi.push_back(0);
  });
  for (std::size_t ci = 0; ci < s_.candidates.size(); ++ci) {
    const SlamCandidate& c = s_.candidates[ci];
    if (!c.ray3d || !appearanceOf(c.id)) continue;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> Jp, Jl;
    if (!projectWorldPoint(cam, mount, est.mean, c.point(c.mean_depth_m), &uv, &Jp, &Jl) ||
        !nearImage(cam, uv))
      continue;
    const Eigen::Matrix3d Cd = c.sigma_depth_m * c.sigma_depth_m * c.dir3 * c.dir3.transpose();
    in.predicted_px.push_back(uv);
    in.innovation_cov_px2.push_back(Jp * est.cov * Jp.transpose() + Jl * Cd * Jl.transpose() + R2);
    rowId.push_back(c.id);
    rowCand.push_back(1);
    rowCi.push_back(ci);
  }
  const int rows = static_cast<int>(rowId.size());
  std::vector<int> featToRow(static_cast<std::size_t>(m), -1);
  MatchResult r;
  if (rows > 0 && m > 0) {
    in.landmark_desc = cv::Mat(rows, z.descriptors.cols, CV_32F);
    for (int q = 0; q < rows; ++q) {
      const auto& dsc = appearanceOf(rowId[static_cast<std::size_t>(q)])->descriptor;
      if (static_cast<int>(dsc.size()) != z.descriptors.cols)
        throw Error("slam: landmark " + std::to_string(rowId[static_cast<std::size_t>(q)]) +
                    " has a " + std::to_string(dsc.size()) + "-D descriptor, the features " +
                    std::to_string(z.descriptors.cols));
      std::copy(dsc.begin(), dsc.end(), in.landmark_desc.ptr<float>(q));
    }
    z.descriptors.convertTo(in.feature_desc, CV_32F);
    in.feature_px = z.uv;
    if (!z.signs.empty()) {
      in.feature_sign = z.signs;
      for (int id : rowId) in.landmark_sign.push_back(appearanceOf(id)->sign);
    }
    r = matchFeatures(in, mo);
    featToRow = r.feature_to_landmark;
  }

  // Map management: count the attempts and hits of the landmark rows; delete the unreliable.
  if (s_.attempts.size() < s_.appearance.size()) {
    s_.attempts.resize(s_.appearance.size(), 0);
    s_.hits.resize(s_.appearance.size(), 0);
  }
  {
    std::vector<std::uint8_t> hit(static_cast<std::size_t>(rows), 0);
    for (int j = 0; j < m; ++j)
      if (featToRow[static_cast<std::size_t>(j)] >= 0) hit[static_cast<std::size_t>(featToRow[static_cast<std::size_t>(j)])] = 1;
    for (int q = 0; q < rows; ++q) {
      if (rowCand[static_cast<std::size_t>(q)]) continue;
      const auto id = static_cast<std::size_t>(rowId[static_cast<std::size_t>(q)]);
      ++s_.attempts[id];
      s_.hits[id] += hit[static_cast<std::size_t>(q)];
      if (o_.slam_landmark_min_match_ratio > 0.0 && s_.attempts[id] >= o_.slam_landmark_min_attempts &&
          s_.hits[id] < o_.slam_landmark_min_match_ratio * s_.attempts[id])
        s_.appearance[id].reset();
    }
  }
  // FastSLAM 2.0: every pose drawn again given the matched landmarks (weights included).
  const bool fs2 = modes_.proposal == SlamModes::Proposal::FastSlam2;
  if (fs2) {
    std::vector<std::pair<int, Eigen::Vector2d>> known;
    for (int j = 0; j < m; ++j) {
      const int q = featToRow[static_cast<std::size_t>(j)];
      if (q >= 0 && !rowCand[static_cast<std::size_t>(q)])
        known.emplace_back(rowId[static_cast<std::size_t>(q)], z.uv[static_cast<std::size_t>(j)]);
    }
    if (!known.empty()) proposeFastSlam2Pixels(known, cam, mount);
  }
  // Mapped landmarks: per particle EKF update and weight.
  const double wOut = o_.slam_outlier_weight;
  const double area = std::max(1.0, static_cast<double>(cam.width) * cam.height);
  const double logUniform = std::log(std::max(wOut / area, 1e-300));
  std::vector<std::size_t> candMatched;  // candidate indices matched this frame
  std::vector<Eigen::Vector2d> candUv;
  for (int j = 0; j < m; ++j) {
    const int q = featToRow[static_cast<std::size_t>(j)];
    if (q < 0) continue;
    const int id = rowId[static_cast<std::size_t>(q)];
    const Eigen::Vector2d& zj = z.uv[static_cast<std::size_t>(j)];
    SlamPair pr;
    pr.observation = j;
    pr.landmark_id = id;
    pr.measured = zj.x();
    pr.measured_px = zj;
    pr.predicted_px = in.predicted_px[static_cast<std::size_t>(q)];
    pr.predicted = pr.predicted_px.x();
    if (rowCand[static_cast<std::size_t>(q)]) {
      pr.kind = SlamPair::Candidate;
      candMatched.push_back(rowCi[static_cast<std::size_t>(q)]);
      candUv.push_back(zj);
      pairs.push_back(pr);
      continue;
    }
    pr.kind = SlamPair::Landmark;
    for (std::size_t i = 0; i < n; ++i) {
      const SlamLandmark* L = s_.maps[i].find(id);
      if (!L) continue;
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> Jl;
      if (!projectWorldPoint(cam, mount, s_.poses[i], L->mean, &uv, nullptr, &Jl) ||
          !nearImage(cam, uv)) {
        if (!fs2) s_.logw[i] += logUniform;
        continue;
      }
      const Eigen::Vector2d e = zj - uv;
      const Eigen::Matrix2d PJ = Jl * L->cov * Jl.transpose();
      const Eigen::Matrix2d S = PJ + R2;
      double chi = 0.0;
      logGauss2(e, S, &chi);
      const double lg = logGauss2(e, PJ + Rw, nullptr);
      const double g = (1.0 - wOut) * std::exp(lg);
      if (!fs2) s_.logw[i] += wOut > 0.0 ? std::log(g + wOut / area) : lg;
      if (!(chi <= o_.slam_gate_chi2)) continue;
      SlamLandmark u = *L;
      const Eigen::Matrix<double, 3, 2> K = L->cov * Jl.transpose() * S.inverse();
      u.mean += K * e;
      Eigen::Matrix3d Pn = (Eigen::Matrix3d::Identity() - K * Jl) * L->cov;
      u.cov = 0.5 * (Pn + Pn.transpose());
      ++u.observations;
      s_.maps[i].set(u);
    }
    pairs.push_back(pr);
  }

  // Candidates: matched ones reweight; unmatched ones age; converged ones become landmarks.
  std::vector<std::uint8_t> drop(s_.candidates.size(), 0), seen(s_.candidates.size(), 0);
  for (std::size_t q = 0; q < candMatched.size(); ++q) {
    const std::size_t ci = candMatched[q];
    SlamCandidate& c = s_.candidates[ci];
    seen[ci] = 1;
    if (updateCandidatePixel(c, candUv[q], cam, mount, est)) {
      convertRay(c, cam, mount, est);
      if (converged) converged->push_back(c.id);
      drop[ci] = 1;
    } else if (c.frames >= o_.slam_cand_max_frames || c.alive == 0) {
      drop[ci] = 2;
    }
  }
  for (std::size_t ci = 0; ci < s_.candidates.size(); ++ci) {
    SlamCandidate& c = s_.candidates[ci];
    if (!c.ray3d || seen[ci]) continue;
    if (++c.missed >= o_.slam_cand_max_missed) drop[ci] = 2;
  }
  {
    std::size_t w = 0;
    for (std::size_t ci = 0; ci < s_.candidates.size(); ++ci) {
      if (drop[ci] == 2) {
        const int id = s_.candidates[ci].id;
        if (id >= 0 && static_cast<std::size_t>(id) < s_.appearance.size())
          s_.appearance[static_cast<std::size_t>(id)].reset();
      }
      if (drop[ci]) continue;
      if (w != ci) s_.candidates[w] = std::move(s_.candidates[ci]);
      ++w;
    }
    s_.candidates.resize(w);
  }

  // New candidates from the strongest unmatched features.
  std::vector<int> fresh;
  for (int j = 0; j < m; ++j)
    if (featToRow[static_cast<std::size_t>(j)] < 0) fresh.push_back(j);
  if (!z.response.empty())
    std::stable_sort(fresh.begin(), fresh.end(), [&](int a, int b) {
      return z.response[static_cast<std::size_t>(a)] > z.response[static_cast<std::size_t>(b)];
    });
  if (static_cast<int>(fresh.size()) > o_.slam_camera_new_max)
    fresh.resize(static_cast<std::size_t>(o_.slam_camera_new_max));
  const Eigen::Vector3d origin = mount.centre(est.mean);
  for (int j : fresh) {
    const Eigen::Vector2d& zj = z.uv[static_cast<std::size_t>(j)];
    const Eigen::Vector3d dir = mount.directionToWorld(est.mean, cam.unproject(zj));
    const int id = s_.next_id++;
    auto app = std::make_shared<SlamAppearance>();
    app->descriptor.assign(z.descriptors.ptr<float>(j), z.descriptors.ptr<float>(j) + z.descriptors.cols);
    app->sign = z.signs.empty() ? 0 : z.signs[static_cast<std::size_t>(j)];
    if (s_.appearance.size() <= static_cast<std::size_t>(id))
      s_.appearance.resize(static_cast<std::size_t>(id) + 1);
    s_.appearance[static_cast<std::size_t>(id)] = std::move(app);
    s_.candidates.push_back(makeCandidateRay(id, origin, dir));
    SlamPair pr;
    pr.observation = j;
    pr.landmark_id = id;
    pr.kind = SlamPair::NewCandidate;
    pr.measured = pr.predicted = zj.x();
    pr.measured_px = pr.predicted_px = zj;
    pairs.push_back(pr);
  }
  normalize();
  if (fs2) s_.anchor = s_.poses;
  std::sort(pairs.begin(), pairs.end(),
            [](const SlamPair& a, const SlamPair& b) { return a.observation < b.observation; });
  if (detail) {
    in.landmark_desc = cv::Mat();
    in.feature_desc = cv::Mat();
    detail->input = std::move(in);
    detail->match = std::move(r);
    detail->row_ids = std::move(rowId);
    detail->row_is_candidate = std::move(rowCand);
  }
  return pairs;
}

}  // namespace monoscope
