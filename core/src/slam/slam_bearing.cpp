// FastSLAM's bearing update (bearing-only logs): known ids, per-particle candidates, ids
// dropped (Hungarian), the shared candidates' histograms and their conversion (slam_filter.h).
#include "slam_updates.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "monoscope/error.h"
#include "slam_math.h"

#include "monoscope/assignment.h"

namespace monoscope {

using slam_detail::kLog2Pi;
using slam_detail::rot2;

std::vector<SlamPair> SlamFilter::observe(const std::vector<std::pair<double, int>>& z,
                                          const BearingSensor& s, std::vector<int>* converged) {
  return SlamBearingUpdate(*this).observe(z, s, converged);
}

std::vector<SlamPair> SlamBearingUpdate::observe(const std::vector<std::pair<double, int>>& z,
                                          const BearingSensor& s, std::vector<int>* converged) {
  if (modes_.association == SlamModes::Association::Hungarian) return observeUnknown(z, s, converged);
  std::vector<SlamPair> pairs;
  if (s_.poses.empty()) return pairs;
  const bool fs2 = modes_.proposal == SlamModes::Proposal::FastSlam2;
  if (fs2) {
    std::vector<std::size_t> known;
    // Observations of landmarks mapped in some particle (known ids: every particle, unless the
    // candidates are per particle); a particle without the landmark skips it.
    for (std::size_t j = 0; j < z.size(); ++j) {
      if (z[j].second < 0) continue;
      for (const SlamMap& m : s_.maps)
        if (m.find(z[j].second)) {
          known.push_back(j);
          break;
        }
    }
    if (!known.empty()) proposeFastSlam2(z, known, s);
  }
  if (modes_.candidates == SlamModes::Candidates::Particle) {
    // Switched to per-particle candidates during a run: they start empty.
    s_.particle_candidates.resize(s_.poses.size());
    const std::size_t best = bestParticle();
    for (std::size_t j = 0; j < z.size(); ++j) {
      const int id = z[j].second;
      if (id < 0) continue;
      SlamPair pr;
      pr.observation = static_cast<int>(j);
      pr.landmark_id = pr.true_landmark_id = id;
      pr.measured = z[j].first;
      const SlamLandmark* L = s_.maps[best].find(id);
      if (L) pr.predicted = s.bearing(s_.poses[best], L->mean.head<2>());
      bool anyConverged = false;
      for (std::size_t i = 0; i < s_.poses.size(); ++i) {
        bool conv = false;
        const SlamPair::Kind k = observeParticle(i, z[j].first, id, s, !fs2, &conv);
        if (i == best) {
          pr.kind = k;
          if (k != SlamPair::Landmark) pr.predicted = z[j].first;
        }
        if (conv && i == best) anyConverged = true;
      }
      if (anyConverged && converged) converged->push_back(id);
      pairs.push_back(pr);
    }
    normalize();
    if (fs2) s_.anchor = s_.poses;
    return pairs;
  }
  bool haveEst = false;
  SlamEstimate est;
  for (std::size_t j = 0; j < z.size(); ++j) {
    const double b = z[j].first;
    const int id = z[j].second;
    if (id < 0) continue;
    SlamPair pr;
    pr.observation = static_cast<int>(j);
    pr.landmark_id = id;
    pr.true_landmark_id = id;
    pr.measured = b;
    // Known ids: every particle's map holds the same ids (candidates convert into all maps).
    if (s_.maps[0].find(id)) {
      pr.kind = SlamPair::Landmark;
      const std::size_t best = bestParticle();
      for (std::size_t i = 0; i < s_.poses.size(); ++i) {
        // FastSLAM 2.0 weighted this observation in proposeFastSlam2.
        const double pred = updateLandmark(i, *s_.maps[i].find(id), b, s, !fs2);
        if (i == best) pr.predicted = pred;
      }
      pairs.push_back(pr);
      continue;
    }
    if (!haveEst) {
      est = estimate();
      haveEst = true;
    }
    auto it = std::find_if(s_.candidates.begin(), s_.candidates.end(),
                           [id](const SlamCandidate& c) { return c.id == id; });
    if (it != s_.candidates.end()) {
      pr.kind = SlamPair::Candidate;
      const Eigen::Vector2d u(std::cos(it->direction_rad), std::sin(it->direction_rad));
      pr.predicted = s.bearing(est.mean, it->origin + it->mean_depth_m * u);
      updateCandidate(*it, b, s, est, converged);
      pairs.push_back(pr);
      continue;
    }
    // A first sighting: a new candidate along the ray from the mean pose.
    s_.candidates.push_back(makeCandidate(id, b, s, est));
    pr.kind = SlamPair::NewCandidate;
    pr.predicted = b;
    pairs.push_back(pr);
  }
  normalize();
  if (fs2) s_.anchor = s_.poses;
  return pairs;
}

double SlamBearingUpdate::updateLandmark(std::size_t i, const SlamLandmark& L, double b,
                                  const BearingSensor& s, bool weigh) {
  const double sig2 = o_.slam_bearing_sigma * o_.slam_bearing_sigma;
  const double wOut = o_.slam_outlier_weight;
  Eigen::RowVector2d J;
  const double pred = s.bearing(s_.poses[i], L.mean.head<2>(), nullptr, &J);
  const double e = wrapPi(b - pred);
  const Eigen::Matrix2d P = L.cov.topLeftCorner<2, 2>();
  const double JPJ = (J * P * J.transpose())(0, 0);
  const double S = JPJ + sig2;
  const double chi = e * e / S;
  if (weigh) {
    const double Sw = JPJ + weightSig2();
    const double g = (1.0 - wOut) * std::exp(-0.5 * (e * e / Sw + kLog2Pi + std::log(Sw)));
    s_.logw[i] += std::log(g + wOut / (2.0 * s.fov_half_rad));
  }
  if (chi <= o_.slam_gate_chi2) {
    SlamLandmark u = L;
    const Eigen::Vector2d K = P * J.transpose() / S;
    u.mean.head<2>() += K * e;
    const Eigen::Matrix2d Pn = (Eigen::Matrix2d::Identity() - K * J) * P;
    u.cov.topLeftCorner<2, 2>() = 0.5 * (Pn + Pn.transpose());
    ++u.observations;
    s_.maps[i].set(u);
  }
  return pred;
}

SlamPair::Kind SlamBearingUpdate::observeParticle(std::size_t i, double b, int id,
                                           const BearingSensor& s, bool weighLandmark,
                                           bool* converged) {
  const Pose2& pose = s_.poses[i];
  if (const SlamLandmark* L = s_.maps[i].find(id)) {
    updateLandmark(i, *L, b, s, weighLandmark);
    return SlamPair::Landmark;
  }
  auto& cands = s_.particle_candidates[i];
  auto it = std::find_if(cands.begin(), cands.end(),
                         [id](const std::shared_ptr<const SlamCandidate>& c) { return c->id == id; });
  if (it == cands.end()) {
    SlamEstimate e;
    e.mean = pose;
    cands.push_back(std::make_shared<const SlamCandidate>(makeCandidate(id, b, s, e)));
    return SlamPair::NewCandidate;
  }
  const double sig2 = o_.slam_bearing_sigma * o_.slam_bearing_sigma, sigW2 = weightSig2();
  const double wOut = o_.slam_outlier_weight;
  const double uniform = wOut / (2.0 * s.fov_half_rad);
  SlamCandidate c = **it;
  const Eigen::Vector2d u(std::cos(c.direction_rad), std::sin(c.direction_rad));
  const std::size_t H = c.depth_m.size();
  // lw: the reweighting (weight times N(e; 0, S)); lm: the same times the prior mass, whose
  // normalised sum is the predictive likelihood of b under the histogram.
  std::vector<double> lw(H, -std::numeric_limits<double>::infinity()), lm = lw;
  double mx = -std::numeric_limits<double>::infinity(), mass = 0.0;
  for (std::size_t k = 0; k < H; ++k) {
    if (c.pruned[k]) continue;
    const double d = wrapPi(b - s.bearing(pose, c.origin + c.depth_m[k] * u));
    lw[k] = std::log(c.weight[k]) - 0.5 * d * d / sig2;
    const double m = c.weight[k] * histogramPriorMass(hist_, c, k);
    mass += m;
    lm[k] = std::log(m) - 0.5 * d * d / sigW2;
    mx = std::max(mx, lm[k]);
  }
  if (mass > 0.0 && std::isfinite(mx)) {
    double sum = 0.0;
    for (std::size_t k = 0; k < H; ++k)
      if (std::isfinite(lm[k])) sum += std::exp(lm[k] - mx);
    const double lg = mx + std::log(sum / mass) - 0.5 * (kLog2Pi + std::log(sigW2));
    s_.logw[i] += std::log((1.0 - wOut) * std::exp(lg) + uniform);
  }
  ++c.frames;
  const bool ok = reweightHistogram(hist_, c, lw);
  if (ok) {
    SlamEstimate e;
    e.mean = pose;
    convertInto(i, c, s, e);
    *converged = true;
  }
  if (ok || c.frames >= o_.slam_cand_max_frames)
    cands.erase(it);
  else
    *it = std::make_shared<const SlamCandidate>(std::move(c));
  return SlamPair::Candidate;
}

SlamCandidate SlamBearingUpdate::makeCandidate(int id, double b, const BearingSensor& s,
                                        const SlamEstimate& est) const {
  SlamCandidate c;
  c.id = id;
  c.origin = s.position(est.mean);
  c.direction_rad = wrapPi(est.mean.beta + s.yaw_rad + b + 0.5 * kPi);
  setDepthHypotheses(hist_, &c);
  return c;
}

std::vector<SlamPair> SlamBearingUpdate::observeUnknown(const std::vector<std::pair<double, int>>& z,
                                                 const BearingSensor& s,
                                                 std::vector<int>* converged) {
  std::vector<SlamPair> pairs;
  const std::size_t n = s_.poses.size();
  if (n == 0 || z.empty()) return pairs;
  const int m = static_cast<int>(z.size());
  const double sig2 = o_.slam_bearing_sigma * o_.slam_bearing_sigma;
  const double wOut = o_.slam_outlier_weight;
  const double uniform = wOut / (2.0 * s.fov_half_rad);
  const double logClutter = std::log(std::max(uniform, 1e-300));
  const double gate = o_.slam_assoc_gate_chi2;
  const std::size_t best = bestParticle();
  std::vector<int> bestAssoc(static_cast<std::size_t>(m), -1);
  std::vector<double> bestPred(static_cast<std::size_t>(m), 0.0);
  AssignmentOptions ao;
  ao.row_unmatched_cost = 0.0;   // a landmark may go unseen
  ao.col_unmatched_cost = gate;  // a bearing may be clutter or new
  struct Seen {
    const SlamLandmark* l;
    double pred, S;
    Eigen::RowVector2d J;
  };
  std::vector<Seen> seen;
  for (std::size_t i = 0; i < n; ++i) {
    seen.clear();
    s_.maps[i].forEach([&](const SlamLandmark& l) {
      Eigen::RowVector2d J;
      const double pred = s.bearing(s_.poses[i], l.mean.head<2>(), nullptr, &J);
      if (std::fabs(pred) > s.fov_half_rad + 3.0 * o_.slam_bearing_sigma) return;
      const Eigen::Matrix2d P = l.cov.topLeftCorner<2, 2>();
      seen.push_back({&l, pred, (J * P * J.transpose())(0, 0) + sig2, J});
    });
    std::vector<int> colToRow(static_cast<std::size_t>(m), -1);
    if (!seen.empty()) {
      const int rows = static_cast<int>(seen.size());
      std::vector<double> c(static_cast<std::size_t>(rows) * static_cast<std::size_t>(m));
      for (int r = 0; r < rows; ++r)
        for (int j = 0; j < m; ++j) {
          const Seen& q = seen[static_cast<std::size_t>(r)];
          const double e = wrapPi(z[static_cast<std::size_t>(j)].first - q.pred);
          const double chi = e * e / q.S;
          c[static_cast<std::size_t>(r) * static_cast<std::size_t>(m) + static_cast<std::size_t>(j)] =
              chi <= gate ? chi : kForbiddenCost;
        }
      colToRow = solveAssignment(c.data(), rows, m, ao).col_to_row;
    }
    for (int j = 0; j < m; ++j) {
      const int r = colToRow[static_cast<std::size_t>(j)];
      if (r < 0) {
        s_.logw[i] += logClutter;
        continue;
      }
      const Seen& q = seen[static_cast<std::size_t>(r)];
      const double e = wrapPi(z[static_cast<std::size_t>(j)].first - q.pred);
      const double chi = e * e / q.S;
      const double g = (1.0 - wOut) * std::exp(-0.5 * (chi + kLog2Pi + std::log(q.S)));
      s_.logw[i] += std::log(g + uniform);
      if (i == best) {
        bestAssoc[static_cast<std::size_t>(j)] = q.l->id;
        bestPred[static_cast<std::size_t>(j)] = q.pred;
      }
      SlamLandmark u = *q.l;
      const Eigen::Matrix2d P = u.cov.topLeftCorner<2, 2>();
      const Eigen::Vector2d K = P * q.J.transpose() / q.S;
      u.mean.head<2>() += K * e;
      Eigen::Matrix2d Pn = (Eigen::Matrix2d::Identity() - K * q.J) * P;
      u.cov.topLeftCorner<2, 2>() = 0.5 * (Pn + Pn.transpose());
      ++u.observations;
      s_.maps[i].set(u);  // q.l is not used after this: seen is rebuilt per particle
    }
  }
  // The bearings the best particle left unmatched feed the shared candidates.
  const SlamEstimate est = estimate();
  std::vector<int> usedCandidates;
  for (int j = 0; j < m; ++j) {
    SlamPair pr;
    pr.observation = j;
    pr.measured = z[static_cast<std::size_t>(j)].first;
    pr.true_landmark_id = z[static_cast<std::size_t>(j)].second;
    if (bestAssoc[static_cast<std::size_t>(j)] >= 0) {
      pr.kind = SlamPair::Landmark;
      pr.landmark_id = bestAssoc[static_cast<std::size_t>(j)];
      pr.predicted = bestPred[static_cast<std::size_t>(j)];
      pairs.push_back(pr);
      continue;
    }
    int bestId = -1;
    double bestChi = gate, bestPr = 0.0;
    for (const SlamCandidate& c : s_.candidates) {
      if (std::find(usedCandidates.begin(), usedCandidates.end(), c.id) != usedCandidates.end())
        continue;
      const Eigen::Vector2d u(std::cos(c.direction_rad), std::sin(c.direction_rad));
      for (std::size_t k = 0; k < c.depth_m.size(); ++k) {
        if (c.pruned[k]) continue;
        const double pred = s.bearing(est.mean, c.origin + c.depth_m[k] * u);
        const double e = wrapPi(pr.measured - pred);
        if (e * e / sig2 < bestChi) {
          bestChi = e * e / sig2;
          bestId = c.id;
          bestPr = pred;
        }
      }
    }
    if (bestId >= 0) {
      usedCandidates.push_back(bestId);
      pr.kind = SlamPair::Candidate;
      pr.landmark_id = bestId;
      pr.predicted = bestPr;
      auto it = std::find_if(s_.candidates.begin(), s_.candidates.end(),
                             [bestId](const SlamCandidate& c) { return c.id == bestId; });
      updateCandidate(*it, pr.measured, s, est, converged);
    } else {
      pr.kind = SlamPair::NewCandidate;
      pr.landmark_id = s_.next_id++;
      pr.predicted = pr.measured;
      s_.candidates.push_back(makeCandidate(pr.landmark_id, pr.measured, s, est));
    }
    pairs.push_back(pr);
  }
  normalize();
  return pairs;
}

void SlamBearingUpdate::updateCandidate(SlamCandidate& c, double z, const BearingSensor& s,
                                 const SlamEstimate& e, std::vector<int>* converged) {
  const double sig2 = o_.slam_bearing_sigma * o_.slam_bearing_sigma;
  const Eigen::Vector2d u(std::cos(c.direction_rad), std::sin(c.direction_rad));
  const std::size_t H = c.depth_m.size();
  std::vector<double> lw(H, -std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < H; ++k) {
    if (c.pruned[k]) continue;
    const Eigen::Vector2d pt = c.origin + c.depth_m[k] * u;
    Eigen::RowVector3d J;
    const double pred = s.bearing(e.mean, pt, &J);
    const double S = sig2 + (J * e.cov * J.transpose())(0, 0);
    const double d = wrapPi(z - pred);
    lw[k] = std::log(c.weight[k]) - 0.5 * (d * d / S + std::log(S));
  }
  ++c.frames;
  const bool ok = reweightHistogram(hist_, c, lw);
  const int id = c.id;
  if (ok) {
    convert(c, s, e);
    if (converged) converged->push_back(id);
  }
  if (ok || c.frames >= o_.slam_cand_max_frames) {
    s_.candidates.erase(std::find_if(s_.candidates.begin(), s_.candidates.end(),
                                     [id](const SlamCandidate& x) { return x.id == id; }));
  }
}

void SlamBearingUpdate::convert(const SlamCandidate& c, const BearingSensor& s, const SlamEstimate& e) {
  for (std::size_t i = 0; i < s_.poses.size(); ++i) convertInto(i, c, s, e);
}

void SlamBearingUpdate::convertInto(std::size_t i, const SlamCandidate& c, const BearingSensor& s,
                             const SlamEstimate& e) {
  const Eigen::Vector2d u(std::cos(c.direction_rad), std::sin(c.direction_rad));
  const Eigen::Vector2d nrm(-u.y(), u.x());
  const Eigen::Vector2d mean = c.origin + c.mean_depth_m * u;
  // Lateral spread: the bearing noise at the distance seen from the current pose.
  const double dist = (mean - s.position(e.mean)).norm();
  const double lat = std::max(c.mean_depth_m, dist) * o_.slam_bearing_sigma;
  const Eigen::Matrix2d C = c.sigma_depth_m * c.sigma_depth_m * u * u.transpose() +
                            lat * lat * nrm * nrm.transpose();
  const Eigen::Vector2d pe(e.mean.x, e.mean.y);
  const Pose2& p = s_.poses[i];
  const Eigen::Matrix2d R = rot2(wrapPi(p.beta - e.mean.beta));
  SlamLandmark L;
  L.id = c.id;
  L.mean.head<2>() = Eigen::Vector2d(p.x, p.y) + R * (mean - pe);
  L.mean.z() = 0.0;
  L.cov.setZero();
  L.cov.topLeftCorner<2, 2>() = R * C * R.transpose();
  L.observations = c.frames + 1;
  s_.maps[i].set(L);
}

}  // namespace monoscope
