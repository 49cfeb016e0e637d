// The FastSLAM filter's core: construction, motion, weights, estimate, islands and resampling
// (slam_filter.h). The sensor updates are in slam_bearing.cpp and slam_camera.cpp.
#include "monoscope/slam_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "monoscope/error.h"

namespace monoscope {

SlamFilter::SlamFilter(const SlamOptions& o, const MotionOptions& m, std::uint64_t seed)
    : o_(o), motion_(makeMotionModel(m)) {
  std::string why;
  if (!o_.IsValid(&why)) throw Error(why);
  modes_ = SlamModes::from(o_);
  hist_ = HistogramOptions::from(o_);
  s_.rng.reseed(seed);
}

void SlamFilter::setOptions(const SlamOptions& o, const MotionOptions& m) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  modes_ = SlamModes::from(o);
  hist_ = HistogramOptions::from(o);
  o_ = o;
  motion_ = makeMotionModel(m);
}

void SlamFilter::init(const Pose2& start, double t) {
  const auto n = static_cast<std::size_t>(o_.slam_particles);
  s_.poses.assign(n, start);
  s_.logw.assign(n, 0.0);
  s_.log_evidence = 0.0;
  s_.log_weight_sum = std::log(static_cast<double>(n));
  s_.maps.assign(n, SlamMap());
  s_.paths.assign(n, nullptr);
  s_.candidates.clear();
  s_.particle_candidates.assign(modes_.candidates == SlamModes::Candidates::Particle ? n : 0, {});
  for (auto& p : s_.poses) {
    p.x += s_.rng.gaussian(o_.slam_init_sigma_xy);
    p.y += s_.rng.gaussian(o_.slam_init_sigma_xy);
    p.beta = wrapTwoPi(p.beta + s_.rng.gaussian(o_.slam_init_sigma_beta));
  }
  s_.anchor = s_.poses;
  (void)t;
}

void SlamFilter::predict(const Pose2& odomPrev, const Pose2& odomCur, double dt_s) {
  if (s_.poses.empty()) return;
  motion_->propagate(odomPrev, odomCur, s_.poses.data(), s_.poses.size(), s_.rng);
  if (dt_s > 0.0 && (o_.slam_time_sigma_xy > 0.0 || o_.slam_time_sigma_beta > 0.0)) {
    const double r = std::sqrt(dt_s);
    const double sxy = o_.slam_time_sigma_xy * r, sb = o_.slam_time_sigma_beta * r;
    for (auto& p : s_.poses) {
      p.x += s_.rng.gaussian(sxy);
      p.y += s_.rng.gaussian(sxy);
      p.beta = wrapTwoPi(p.beta + s_.rng.gaussian(sb));
    }
  }
}

void SlamFilter::normalize() {
  if (s_.logw.empty()) return;
  const double m = *std::max_element(s_.logw.begin(), s_.logw.end());
  if (!std::isfinite(m)) {
    s_.log_evidence = -std::numeric_limits<double>::infinity();
    std::fill(s_.logw.begin(), s_.logw.end(), 0.0);
    s_.log_weight_sum = std::log(static_cast<double>(s_.logw.size()));
    return;
  }
  double sum = 0.0;
  for (auto& w : s_.logw) sum += std::exp(w -= m);
  const double lse = std::log(sum);
  s_.log_evidence += m + lse - s_.log_weight_sum;
  s_.log_weight_sum = lse;
}

std::vector<double> SlamFilter::normalizedWeights() const {
  std::vector<double> w(s_.logw.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) sum += (w[i] = std::exp(s_.logw[i]));
  if (!(sum > 0.0)) {
    std::fill(w.begin(), w.end(), w.empty() ? 0.0 : 1.0 / static_cast<double>(w.size()));
    return w;
  }
  for (auto& x : w) x /= sum;
  return w;
}

double SlamFilter::nEff() const {
  const auto w = normalizedWeights();
  double s2 = 0.0;
  for (double x : w) s2 += x * x;
  return s2 > 0.0 ? 1.0 / s2 : 0.0;
}

std::size_t SlamFilter::bestParticle() const {
  return s_.logw.empty() ? 0
                         : static_cast<std::size_t>(
                               std::max_element(s_.logw.begin(), s_.logw.end()) - s_.logw.begin());
}

SlamEstimate SlamFilter::estimate() const {
  if (s_.poses.empty()) return SlamEstimate();
  return weightedPoseEstimate(s_.poses, normalizedWeights());
}

void SlamFilter::recordPaths(double t) {
  for (std::size_t i = 0; i < s_.poses.size(); ++i)
    s_.paths[i] = std::make_shared<const SlamPathNode>(t, s_.poses[i], std::move(s_.paths[i]));
}

std::vector<SlamCandidate> SlamFilter::candidatesOf(std::size_t i) const {
  if (modes_.candidates != SlamModes::Candidates::Particle || i >= s_.particle_candidates.size())
    return s_.candidates;
  std::vector<SlamCandidate> out;
  for (const auto& c : s_.particle_candidates[i]) out.push_back(*c);
  return out;
}

std::size_t SlamFilter::islandCount() const {
  return std::min(s_.poses.size(), static_cast<std::size_t>(o_.slam_islands));
}

std::size_t SlamFilter::islandBegin(std::size_t k) const {
  const std::size_t K = islandCount();
  return K == 0 ? 0 : k * s_.poses.size() / K;
}

std::size_t SlamFilter::islandOf(std::size_t i) const {
  const std::size_t n = s_.poses.size(), K = islandCount();
  if (K <= 1) return 0;
  // The largest k with floor(k n / K) <= i, i.e. k n < (i + 1) K.
  return std::min(K - 1, ((i + 1) * K - 1) / n);
}

bool SlamFilter::logMass(std::size_t b, std::size_t e, double* lmax, double* sum) const {
  const double m = *std::max_element(s_.logw.begin() + static_cast<std::ptrdiff_t>(b),
                                     s_.logw.begin() + static_cast<std::ptrdiff_t>(e));
  if (!std::isfinite(m)) return false;
  double t = 0.0;
  for (std::size_t i = b; i < e; ++i) t += std::exp(s_.logw[i] - m);
  *lmax = m;
  *sum = t;
  return true;
}

std::vector<double> SlamFilter::islandLogEvidence() const {
  const std::size_t n = s_.poses.size(), K = islandCount();
  if (K <= 1) return {s_.log_evidence};
  // The whole mass, sum_i exp(logw_i), stands for exp(log_evidence) when it equals
  // exp(log_weight_sum) (a weight change not yet booked shows in both), and island k's mass for
  // (n_k / n) exp(E_k): E_k = log_evidence + lse_k - log_weight_sum - log(n_k / n).
  std::vector<double> lk(K);
  for (std::size_t k = 0; k < K; ++k) {
    const std::size_t b = islandBegin(k), e = islandBegin(k + 1);
    double m = 0.0, sum = 0.0;
    if (!logMass(b, e, &m, &sum)) {
      lk[k] = -std::numeric_limits<double>::infinity();
      continue;
    }
    const double share = static_cast<double>(e - b) / static_cast<double>(n);
    lk[k] = s_.log_evidence + m + std::log(sum) - s_.log_weight_sum - std::log(share);
  }
  return lk;
}

bool SlamFilter::maybeResample() {
  const std::size_t n = s_.poses.size();
  if (n == 0) return false;
  const std::size_t K = islandCount();
  if (K <= 1) {
    if (nEff() / static_cast<double>(n) >= o_.slam_resample_threshold) return false;
  }
  normalize();  // books every weight change since the last normalisation into the evidence
  const bool pc = s_.particle_candidates.size() == n;
  const bool anchors = s_.anchor.size() == n;
  bool any = false;
  for (std::size_t k = 0; k < K; ++k) {
    const std::size_t b = islandBegin(k), e = islandBegin(k + 1), nk = e - b;
    // The island's own normalised weights (one island: exactly normalizedWeights()).
    std::vector<double> w;
    double lmax = 0.0, lsum = 0.0;
    if (K <= 1) {
      w = normalizedWeights();
    } else {
      double sum = 0.0, s2 = 0.0;
      if (!logMass(b, e, &lmax, &sum)) continue;  // an island without mass stays as it is
      w.resize(nk);
      for (std::size_t i = 0; i < nk; ++i) w[i] = std::exp(s_.logw[b + i] - lmax);
      for (auto& x : w) {
        x /= sum;
        s2 += x * x;
      }
      if (1.0 / s2 / static_cast<double>(nk) >= o_.slam_resample_threshold) continue;
      lsum = lmax + std::log(sum);
    }
    std::vector<Pose2> poses(nk);
    std::vector<SlamMap> maps(nk);
    std::vector<SlamPath> paths(nk);
    std::vector<std::vector<std::shared_ptr<const SlamCandidate>>> cands(pc ? nk : 0);
    std::vector<Pose2> anchor(anchors ? nk : 0);
    const double step = 1.0 / static_cast<double>(nk);
    double u = s_.rng.uniform() * step, c = w[0];
    std::size_t i = 0;
    for (std::size_t m = 0; m < nk; ++m) {
      while (u > c && i + 1 < nk) c += w[++i];
      poses[m] = s_.poses[b + i];
      maps[m] = deepCopy_ ? s_.maps[b + i].deepCopy() : s_.maps[b + i];
      paths[m] = s_.paths[b + i];
      if (pc) cands[m] = s_.particle_candidates[b + i];
      if (anchors) anchor[m] = s_.anchor[b + i];
      u += step;
    }
    for (std::size_t m = 0; m < nk; ++m) {
      s_.poses[b + m] = poses[m];
      s_.maps[b + m] = std::move(maps[m]);
      s_.paths[b + m] = std::move(paths[m]);
      if (pc) s_.particle_candidates[b + m] = std::move(cands[m]);
      if (anchors) s_.anchor[b + m] = anchor[m];
    }
    // The island keeps its total weight, shared equally (one island: all 0).
    const double lw = K <= 1 ? 0.0 : lsum - std::log(static_cast<double>(nk));
    std::fill(s_.logw.begin() + static_cast<std::ptrdiff_t>(b),
              s_.logw.begin() + static_cast<std::ptrdiff_t>(e), lw);
    any = true;
  }
  if (!any) return false;
  if (K <= 1) {
    s_.log_weight_sum = std::log(static_cast<double>(n));
  } else {
    normalize();  // the masses are unchanged: this only re-bases the weights (max 0)
  }
  return true;
}

}  // namespace monoscope
