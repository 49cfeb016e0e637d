// FastSLAM with Davison's histogram landmark initialization (slam.h).
#include "monoscope/slam.h"
#include "monoscope/slam_refine.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "monoscope/assignment.h"
#include "monoscope/error.h"
#include "monoscope/evaluation.h"

namespace monoscope {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Eigen::Matrix2d rot2(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}

constexpr double kLog2Pi = 1.8378770664093453;

}  // namespace

// ---------------------------------------------------------------- options

ParamModule SlamOptions::paramModule() {
  return {"slam", "FastSLAM", MONOSCOPE_PARAM_DEFS(MONOSCOPE_SLAM_PARAMS, "slam"),
          [](const ParamSet& p, std::string* why) {
            SlamOptions o = SlamOptions::fromParams(p);
            return o.IsValid(why);
          }};
}

SlamOptions SlamOptions::fromParams(const ParamSet& p_) {
  SlamOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_SLAM_PARAMS)
  return o_;
}

void SlamOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const SlamOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_SLAM_PARAMS)
}

bool SlamOptions::IsValid(std::string* why_) const {
  const SlamOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_SLAM_PARAMS)
  if (slam_hyp_min_depth >= slam_hyp_max_depth) {
    if (why_) *why_ = "parameter 'slam_hyp_min_depth' must be below slam_hyp_max_depth";
    return false;
  }
  if (slam_association == "hungarian" && slam_proposal == "fastslam2") {
    if (why_) *why_ = "parameter 'slam_proposal' = fastslam2 needs slam_association = ids";
    return false;
  }
  if (slam_candidates == "particle" && slam_association != "ids") {
    if (why_) *why_ = "parameter 'slam_candidates' = particle needs slam_association = ids";
    return false;
  }
  if (slam_islands > slam_particles) {
    if (why_) *why_ = "parameter 'slam_islands' must not exceed slam_particles";
    return false;
  }
  if (slam_init_min_hyps > slam_hyp_count) {
    if (why_) *why_ = "parameter 'slam_init_min_hyps' must not exceed slam_hyp_count";
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- map

const SlamLandmark* SlamMap::find(int id) const {
  if (id < 0 || !root_) return nullptr;
  if (depth_ * kBits < 31 && id >= (1 << (depth_ * kBits))) return nullptr;
  const Node* n = root_.get();
  for (int level = depth_; level >= 1; --level) {
    n = n->child[static_cast<std::size_t>((id >> ((level - 1) * kBits)) & (kFan - 1))].get();
    if (!n) return nullptr;
  }
  return n->leaf.get();
}

namespace {
SlamMap::NodePtr setRec(const SlamMap::Node* n, int level, int id,
                        std::shared_ptr<const SlamLandmark> leaf, bool* added) {
  auto copy = n ? std::make_shared<SlamMap::Node>(*n) : std::make_shared<SlamMap::Node>();
  if (level == 0) {
    *added = !copy->leaf;
    copy->leaf = std::move(leaf);
  } else {
    const auto idx = static_cast<std::size_t>((id >> ((level - 1) * SlamMap::kBits)) &
                                              (SlamMap::kFan - 1));
    copy->child[idx] = setRec(copy->child[idx].get(), level - 1, id, std::move(leaf), added);
  }
  return copy;
}

void forEachRec(const SlamMap::Node* n, int level,
                const std::function<void(const SlamLandmark&)>& f) {
  if (!n) return;
  if (level == 0) {
    if (n->leaf) f(*n->leaf);
    return;
  }
  for (const auto& c : n->child) forEachRec(c.get(), level - 1, f);
}

SlamMap::NodePtr deepRec(const SlamMap::Node* n, int level) {
  if (!n) return nullptr;
  auto copy = std::make_shared<SlamMap::Node>();
  if (level == 0) {
    if (n->leaf) copy->leaf = std::make_shared<SlamLandmark>(*n->leaf);
  } else {
    for (int i = 0; i < SlamMap::kFan; ++i)
      copy->child[static_cast<std::size_t>(i)] =
          deepRec(n->child[static_cast<std::size_t>(i)].get(), level - 1);
  }
  return copy;
}
}  // namespace

void SlamMap::set(const SlamLandmark& l) {
  if (l.id < 0) throw Error("slam map: landmark id must be >= 0, got " + std::to_string(l.id));
  while (depth_ * kBits < 31 && l.id >= (1 << (depth_ * kBits))) {
    if (root_) {
      auto r = std::make_shared<Node>();
      r->child[0] = root_;
      root_ = r;
    }
    ++depth_;
  }
  bool added = false;
  root_ = setRec(root_.get(), depth_, l.id, std::make_shared<const SlamLandmark>(l), &added);
  if (added) ++size_;
}

void SlamMap::forEach(const std::function<void(const SlamLandmark&)>& f) const {
  forEachRec(root_.get(), depth_, f);
}

SlamMap SlamMap::deepCopy() const {
  SlamMap m;
  m.root_ = deepRec(root_.get(), depth_);
  m.depth_ = depth_;
  m.size_ = size_;
  return m;
}

// ---------------------------------------------------------------- paths

SlamPathNode::~SlamPathNode() {
  // Release the chain iteratively: a long unshared history would otherwise recurse once per
  // frame in the shared_ptr destructors.
  auto p = std::move(parent);
  while (p && p.use_count() == 1) {
    auto next = std::move(p->parent);
    p = std::move(next);
  }
}

std::vector<TimedPose> slamPathPoses(const SlamPath& node) {
  std::vector<TimedPose> out;
  for (const SlamPathNode* n = node.get(); n; n = n->parent.get()) out.push_back({n->t, n->pose});
  std::reverse(out.begin(), out.end());
  return out;
}

// ---------------------------------------------------------------- filter

SlamFilter::SlamFilter(const SlamOptions& o, const MotionOptions& m, std::uint64_t seed)
    : o_(o), motion_(makeMotionModel(m)) {
  std::string why;
  if (!o_.IsValid(&why)) throw Error(why);
  s_.rng.reseed(seed);
}

void SlamFilter::setOptions(const SlamOptions& o, const MotionOptions& m) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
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
  s_.particle_candidates.assign(o_.slam_candidates == "particle" ? n : 0, {});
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
  SlamEstimate e;
  if (s_.poses.empty()) return e;
  const auto w = normalizedWeights();
  double x = 0, y = 0, sn = 0, cs = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    x += w[i] * s_.poses[i].x;
    y += w[i] * s_.poses[i].y;
    sn += w[i] * std::sin(s_.poses[i].beta);
    cs += w[i] * std::cos(s_.poses[i].beta);
  }
  e.mean = {x, y, wrapTwoPi(std::atan2(sn, cs))};
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Eigen::Vector3d d(s_.poses[i].x - x, s_.poses[i].y - y,
                            wrapPi(s_.poses[i].beta - e.mean.beta));
    e.cov += w[i] * d * d.transpose();
  }
  return e;
}

void SlamFilter::recordPaths(double t) {
  for (std::size_t i = 0; i < s_.poses.size(); ++i)
    s_.paths[i] = std::make_shared<const SlamPathNode>(t, s_.poses[i], std::move(s_.paths[i]));
}

std::vector<SlamPair> SlamFilter::observe(const std::vector<std::pair<double, int>>& z,
                                          const BearingSensor& s, std::vector<int>* converged) {
  if (o_.slam_association == "hungarian") return observeUnknown(z, s, converged);
  std::vector<SlamPair> pairs;
  if (s_.poses.empty()) return pairs;
  const bool fs2 = o_.slam_proposal == "fastslam2";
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
  if (o_.slam_candidates == "particle") {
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

double SlamFilter::updateLandmark(std::size_t i, const SlamLandmark& L, double b,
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

SlamPair::Kind SlamFilter::observeParticle(std::size_t i, double b, int id,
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
    const double m = c.weight[k] * priorMass(c, k);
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
  const bool ok = reweight(c, lw);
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

std::vector<SlamCandidate> SlamFilter::candidatesOf(std::size_t i) const {
  if (o_.slam_candidates != "particle" || i >= s_.particle_candidates.size()) return s_.candidates;
  std::vector<SlamCandidate> out;
  for (const auto& c : s_.particle_candidates[i]) out.push_back(*c);
  return out;
}

SlamCandidate SlamFilter::makeCandidate(int id, double b, const BearingSensor& s,
                                        const SlamEstimate& est) const {
  SlamCandidate c;
  c.id = id;
  c.origin = s.position(est.mean);
  c.direction_rad = wrapPi(est.mean.beta + s.yaw_rad + b + 0.5 * kPi);
  setDepthHypotheses(&c);
  return c;
}

std::vector<SlamPair> SlamFilter::observeUnknown(const std::vector<std::pair<double, int>>& z,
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

void SlamFilter::proposeFastSlam2(const std::vector<std::pair<double, int>>& z,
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

void SlamFilter::updateCandidate(SlamCandidate& c, double z, const BearingSensor& s,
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
  const bool ok = reweight(c, lw);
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

void SlamFilter::convert(const SlamCandidate& c, const BearingSensor& s, const SlamEstimate& e) {
  for (std::size_t i = 0; i < s_.poses.size(); ++i) convertInto(i, c, s, e);
}

void SlamFilter::convertInto(std::size_t i, const SlamCandidate& c, const BearingSensor& s,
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

SlamSmoothed SlamFilter::smoothed(double temper) const {
  if (!(temper >= 0.0 && temper <= 1.0))
    throw Error("SlamFilter::smoothed: temper must be in [0, 1], got " + std::to_string(temper));
  SlamSmoothed out;
  const std::size_t n = s_.poses.size();
  if (n == 0) return out;
  // Island weights pi_k from the tempered evidence; particle weights within each island.
  const std::vector<double> ev = islandLogEvidence();
  const std::size_t K = ev.size();
  double emax = -std::numeric_limits<double>::infinity();
  for (double e : ev) emax = std::max(emax, e);
  out.island_weights.assign(K, 0.0);
  double psum = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    // An island without mass gets none; tempering by 0 weighs the others alike.
    if (!std::isfinite(ev[k])) continue;
    psum += (out.island_weights[k] = std::exp(temper * (ev[k] - emax)));
  }
  if (!(psum > 0.0)) return out;
  for (auto& x : out.island_weights) x /= psum;
  std::vector<double> w(n, 0.0);
  for (std::size_t k = 0; k < K; ++k) {
    const std::size_t b = islandBegin(k), e = islandBegin(k + 1);
    double lmax = 0.0, sum = 0.0;
    if (out.island_weights[k] == 0.0 || !logMass(b, e, &lmax, &sum)) continue;
    for (std::size_t i = b; i < e; ++i)
      w[i] = out.island_weights[k] * std::exp(s_.logw[i] - lmax) / sum;
  }
  // The paths, newest first: one generation of distinct nodes at a time, each with the summed
  // weight of the particles whose path runs through it. Sums run in the order of the lowest
  // particle index through each node (never in address order), so the bits repeat.
  struct Through {
    const SlamPathNode* node;
    double w;
    std::size_t first;  // the lowest particle index whose path runs through node
  };
  std::vector<Through> gen;
  for (std::size_t i = 0; i < n; ++i)
    if (w[i] > 0.0 && s_.paths[i]) gen.push_back({s_.paths[i].get(), w[i], i});
  std::vector<TimedPose> rev;
  while (!gen.empty()) {
    std::sort(gen.begin(), gen.end(), [](const Through& a, const Through& b) {
      if (a.node != b.node) return std::less<const SlamPathNode*>()(a.node, b.node);
      return a.first < b.first;
    });
    std::size_t m = 0;
    for (std::size_t j = 0; j < gen.size(); ++j) {
      if (m > 0 && gen[m - 1].node == gen[j].node) gen[m - 1].w += gen[j].w;  // first stays lowest
      else gen[m++] = gen[j];
    }
    gen.resize(m);
    std::sort(gen.begin(), gen.end(),
              [](const Through& a, const Through& b) { return a.first < b.first; });
    double x = 0.0, y = 0.0, c = 0.0, sn = 0.0, ws = 0.0;
    for (const Through& g : gen) {
      x += g.w * g.node->pose.x;
      y += g.w * g.node->pose.y;
      c += g.w * std::cos(g.node->pose.beta);
      sn += g.w * std::sin(g.node->pose.beta);
      ws += g.w;
    }
    rev.push_back({gen.front().node->t, Pose2(x / ws, y / ws, std::atan2(sn, c))});
    std::size_t live = 0;
    for (const Through& g : gen)
      if (g.node->parent) gen[live++] = {g.node->parent.get(), g.w, g.first};
    // Paths recorded together end together; one that ends early leaves the others' weights.
    gen.resize(live);
  }
  out.path.assign(rev.rbegin(), rev.rend());
  // The maps: per id, the weighted first and second moments over the holders.
  struct Acc {
    double w = 0.0, wmax = -1.0;
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // sum w (C + mu mu^T)
    SlamLandmark heaviest;
    int observations = 0;
  };
  std::map<int, Acc> acc;
  for (std::size_t i = 0; i < n; ++i) {
    if (w[i] <= 0.0) continue;
    s_.maps[i].forEach([&](const SlamLandmark& l) {
      Acc& a = acc[l.id];
      a.w += w[i];
      a.m += w[i] * l.mean;
      a.second += w[i] * (l.cov + l.mean * l.mean.transpose());
      a.observations = std::max(a.observations, l.observations);
      if (w[i] > a.wmax) {
        a.wmax = w[i];
        a.heaviest = l;
      }
    });
  }
  for (auto& [id, a] : acc) {
    SlamLandmark l = a.heaviest;
    l.mean = a.m / a.w;
    l.cov = a.second / a.w - l.mean * l.mean.transpose();
    l.cov = 0.5 * (l.cov + l.cov.transpose());
    l.observations = a.observations;
    out.map.push_back(std::move(l));
  }
  return out;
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

// ---------------------------------------------------------------- runner

namespace {
struct SlamFilterState final : FilterState {
  SlamState s;
  std::size_t bytes() const override {
    std::size_t b = sizeof(SlamState) + s.poses.size() * (sizeof(Pose2) + 8 + 2 * 16);
    for (const auto& c : s.candidates) b += c.depth_m.size() * 17 + sizeof(c);
    for (const auto& pc : s.particle_candidates) b += pc.size() * 16;
    return b;
  }
};
}  // namespace

namespace {
// The sensor the odometry corrector sees: the log's bearing sensor, or (camera logs) the
// camera's horizontal field of view on its mount (features become bearings by pixelBearing).
BearingSensor correctorSensor(const Dataset& d) {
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

std::shared_ptr<const FeatureExtractor> slamExtractor(const ParamSet& p, const SlamOptions& o) {
  ParamSet q = p;
  const int cap = o.slam_camera_features, surfCap = q.integer("surf_max_keypoints");
  if (cap > 0 && (surfCap == 0 || surfCap > cap))
    q.setOrThrow("surf_max_keypoints", static_cast<double>(cap));
  return makeFeatureExtractor("usurf", q);
}

// The islands' metrics of a frame (SlamFrameResult::island_log_evidence documents them).
void appendIslandMetrics(const SlamFrameResult& r,
                         std::vector<std::pair<std::string, double>>* metrics) {
  const auto& ev = r.island_log_evidence;
  if (ev.size() <= 1) return;
  metrics->push_back({"best_island", static_cast<double>(r.best_island)});
  double lead = -std::numeric_limits<double>::infinity(), second = lead;
  for (double e : ev) {
    if (e > lead) {
      second = lead;
      lead = e;
    } else if (e > second) {
      second = e;
    }
  }
  if (!std::isfinite(lead)) return;
  if (std::isfinite(second)) metrics->push_back({"island_margin", lead - second});
  if (ev.size() > kSlamIslandMetricsMax) return;
  for (std::size_t k = 0; k < ev.size(); ++k)
    if (std::isfinite(ev[k])) metrics->push_back({"island_bf_" + std::to_string(k), ev[k] - lead});
}
}  // namespace

SlamRunner::SlamRunner(const Dataset& d, const ParamSet& p)
    : data_(d), o_(SlamOptions::fromParams(p)),
      filter_(o_, MotionOptions::fromParams(p), p.seed()),
      corrector_(OdometryCorrectionOptions::fromParams(p), correctorSensor(d)),
      match_(MatchOptions::fromParams(p)), params_(p) {
  if (d.empty()) throw Error(d.name() + ": the log has no frames");
  if (d.bearingSensor()) {
    sensor_ = *d.bearingSensor();
  } else {
    if (!d.camera() || !d.info().has_images)
      throw Error(d.name() +
                  ": SLAM needs bearing observations or a camera with images; this log has "
                  "neither");
    extractor_ = slamExtractor(p, o_);
    camera_ = *d.camera();
    mount_ = d.mount();
    sensor_ = correctorSensor(d);
  }
  frameT_.reserve(d.size());
  frameOdom_.reserve(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) {
    frameT_.push_back(d.frame(k).t);
    frameOdom_.push_back(d.frame(k).odometry);
  }
}

void SlamRunner::reset(const ParamSet& p) {
  params_ = p;
  o_ = SlamOptions::fromParams(p);
  filter_ = SlamFilter(o_, MotionOptions::fromParams(p), p.seed());
  corrector_ = OdometryCorrector(OdometryCorrectionOptions::fromParams(p), sensor_);
  match_ = MatchOptions::fromParams(p);
  if (cameraMode()) extractor_ = slamExtractor(p, o_);
}

void SlamRunner::setParams(const ParamSet& p) {
  params_ = p;
  o_ = SlamOptions::fromParams(p);
  filter_.setOptions(o_, MotionOptions::fromParams(p));
  corrector_ = OdometryCorrector(OdometryCorrectionOptions::fromParams(p), sensor_);
  match_ = MatchOptions::fromParams(p);
  if (cameraMode()) extractor_ = slamExtractor(p, o_);
}

std::shared_ptr<const FilterState> SlamRunner::snapshot() const {
  auto s = std::make_shared<SlamFilterState>();
  s->s = filter_.state();
  return s;
}

void SlamRunner::restore(const FilterState& st) {
  const auto* s = dynamic_cast<const SlamFilterState*>(&st);
  if (!s) throw Error("slam: restore() given a state that is not a SLAM state");
  filter_.state() = s->s;
}

std::shared_ptr<const FrameResult> SlamRunner::step(std::size_t k) {
  if (k != filter_.state().next_frame)
    throw Error("slam: step(" + std::to_string(k) + ") but the next frame is " +
                std::to_string(filter_.state().next_frame));
  return std::make_shared<const SlamFrameResult>(stepNext());
}

void SlamRunner::observeImage(std::size_t k, SlamFrameResult& res) {
  SlamState& s = filter_.state();
  const Frame& f = data_.frame(k);
  auto t0 = Clock::now();
  propagateTo(f.t);
  res.timing.predict_ms += msSince(t0);
  if (!f.hasImage()) return;
  const cv::Mat img = data_.image(k);
  t0 = Clock::now();
  FeatureSet fs = extractor_->extract(img);
  res.timing.extract_ms = msSince(t0);
  res.observations = static_cast<int>(fs.keypoints.size());
  SlamFeatures z;
  z.descriptors = fs.descriptors;
  for (const cv::KeyPoint& kp : fs.keypoints) {
    z.uv.emplace_back(kp.pt.x, kp.pt.y);
    z.signs.push_back(kp.class_id);
    z.response.push_back(kp.response);
  }
  t0 = Clock::now();
  res.pairs = filter_.observeFeatures(z, camera_, mount_, match_, &res.converged_ids, &res.match);
  res.timing.update_ms += msSince(t0);
  if (corrector_.enabled()) {
    std::vector<OdometrySighting> seen;
    for (const SlamPair& pr : res.pairs)
      if (pr.kind != SlamPair::NewCandidate)
        seen.push_back({pr.landmark_id, pixelBearing(camera_, mount_, pr.measured_px)});
    corrector_.add(s.odo, f.t, odometryAt(f.t), seen);
  }
  res.keypoints = std::move(fs.keypoints);
}

Pose2 SlamRunner::odometryAt(double t) const {
  return interpolateOdometry(frameT_, frameOdom_, t - o_.slam_odom_delay_s);
}

void SlamRunner::propagateTo(double t) {
  SlamState& s = filter_.state();
  while (s.t < t) {
    const double t1 = std::min(t, s.t + o_.slam_step_max_s);
    const Pose2 o1 = odometryAt(t1);
    const Pose2 scaled =
        odometryTarget(s.odom, o1, corrector_.enabled() ? &s.odo.applied : nullptr,
                       o_.slam_odom_scale_for, o_.slam_odom_scale_rot);
    filter_.predict(s.odom, scaled, t1 - s.t);
    s.odom = o1;
    s.t = t1;
  }
}

std::vector<SlamLandmark> SlamRunner::mapOf(std::size_t i) const {
  const SlamState& s = filter_.state();
  std::vector<SlamLandmark> map;
  s.maps.at(i).forEach([&](const SlamLandmark& l) {
    if (!deletedLandmark(l.id)) map.push_back(l);
  });
  return map;
}

bool SlamRunner::deletedLandmark(int id) const {
  // Camera logs: a deleted landmark (no appearance any more) is not part of the map.
  const auto& app = filter_.state().appearance;
  return cameraMode() && (static_cast<std::size_t>(id) >= app.size() || !app[static_cast<std::size_t>(id)]);
}

SlamFrameResult SlamRunner::stepNext() {
  if (done()) throw Error("slam: no frame left to process");
  const auto tStart = Clock::now();
  SlamState& s = filter_.state();
  const std::size_t k = s.next_frame;
  const Frame& f = data_.frame(k);
  SlamFrameResult res;
  res.frame = k;
  res.time_s = f.t;
  res.ground_truth = f.ground_truth;
  if (!s.initialized) {
    filter_.init(f.ground_truth ? *f.ground_truth : f.odometry, f.t);
    s.t = f.t;
    s.odom = odometryAt(f.t);
    s.initialized = true;
    s.odo = corrector_.initialState();
  }
  const auto& obs = f.bearings;
  res.observations = static_cast<int>(obs.size());
  if (cameraMode()) observeImage(k, res);
  std::size_t g = 0;
  while (!cameraMode() && g < obs.size()) {
    std::size_t h = g + 1;
    while (h < obs.size() && obs[h].t - obs[g].t <= 1e-9) ++h;
    auto t0 = Clock::now();
    propagateTo(obs[g].t);
    res.timing.predict_ms += msSince(t0);
    t0 = Clock::now();
    std::vector<std::pair<double, int>> z;
    for (std::size_t j = g; j < h; ++j) z.emplace_back(obs[j].bearing_rad, obs[j].landmark_id);
    auto pairs = filter_.observe(z, sensor_, &res.converged_ids);
    if (corrector_.enabled()) {
      std::vector<OdometrySighting> seen;
      for (const auto& [bearing, id] : z) seen.push_back({id, bearing});
      corrector_.add(s.odo, obs[g].t, odometryAt(obs[g].t), seen);
    }
    for (auto& p : pairs) {
      p.observation += static_cast<int>(g);
      res.pairs.push_back(p);
    }
    res.timing.update_ms += msSince(t0);
    g = h;
  }
  auto t0 = Clock::now();
  propagateTo(f.t);
  if (corrector_.enabled()) corrector_.endFrame(s.odo, f.t, odometryAt(f.t));
  res.odometry_correction = OdometryCorrector::result(s.odo, corrector_.enabled());
  res.timing.predict_ms += msSince(t0);
  filter_.recordPaths(f.t);

  res.particles = s.poses;
  res.weights = filter_.normalizedWeights();
  res.n_eff = filter_.nEff();
  res.n_eff_ratio = s.poses.empty() ? 0.0 : res.n_eff / static_cast<double>(s.poses.size());
  res.best = filter_.bestParticle();
  res.best_pose = s.poses[res.best];
  res.best_path = s.paths[res.best];
  res.mean = filter_.estimate();
  res.has_estimate = true;
  res.estimate = res.mean.mean;
  res.map = mapOf(res.best);
  res.landmark_count = res.map.size();
  res.candidates = filter_.candidatesOf(res.best);
  res.candidate_count = res.candidates.size();
  // The last frame: the smoothed estimate, from the weights before any resampling.
  if (k + 1 >= data_.size()) {
    auto sm = std::make_shared<SlamSmoothed>(filter_.smoothed(o_.slam_smooth_temper));
    sm->map.erase(std::remove_if(sm->map.begin(), sm->map.end(),
                                 [&](const SlamLandmark& l) { return deletedLandmark(l.id); }),
                  sm->map.end());
    res.smoothed = std::move(sm);
  }

  t0 = Clock::now();
  res.resampled = filter_.maybeResample();
  res.log_evidence = s.log_evidence;
  res.best_island = filter_.islandOf(res.best);
  res.island_log_evidence = filter_.islandLogEvidence();
  res.timing.resample_ms = msSince(t0);
  ++s.steps;
  s.next_frame = k + 1;
  double refineMs = 0.0;
  if (cameraMode()) {
    auto px = std::make_shared<std::vector<SlamObservation>>();
    appendSlamObservations(res, px.get());
    s.pixel_log.push_back(std::move(px));
    if (done() && o_.slam_refine) {
      t0 = Clock::now();
      std::vector<SlamObservation> all;
      for (const auto& v : s.pixel_log) all.insert(all.end(), v->begin(), v->end());
      SlamRunSummary run;
      run.best_path = slamPathPoses(res.best_path);
      run.map = res.map;
      res.refined = std::make_shared<const SlamRefineSummary>(refineSlamRun(data_, params_, run, all));
      refineMs = msSince(t0);
    }
  }
  res.timing.total_ms = msSince(tStart);
  res.timings_ms = {{"predict", res.timing.predict_ms},
                    {"update", res.timing.update_ms},
                    {"resample", res.timing.resample_ms}};
  if (cameraMode()) res.timings_ms.push_back({"extract", res.timing.extract_ms});
  if (res.refined) res.timings_ms.push_back({"refine", refineMs});
  res.metrics = {{"neff_ratio", res.n_eff_ratio},
                 {"landmarks", static_cast<double>(res.landmark_count)},
                 {"candidates", static_cast<double>(res.candidate_count)},
                 {"log_evidence", res.log_evidence}};
  appendIslandMetrics(res, &res.metrics);
  appendOdometryMetrics(res.odometry_correction, &res.metrics);
  return res;
}

SlamRunSummary runSlam(SlamRunner& r, const std::function<void(const SlamFrameResult&)>& each) {
  SlamRunSummary out;
  SlamPath best;
  while (!r.done()) {
    SlamFrameResult f = r.stepNext();
    out.mean_track.push_back({f.time_s, f.estimate});
    best = f.best_path;
    if (r.done()) {
      out.map = f.map;
      out.refined = f.refined;
      out.smoothed = f.smoothed;
    }
    if (each) each(f);
    ++out.frames;
  }
  out.best_path = slamPathPoses(best);
  return out;
}

std::vector<double> landmarkErrors(const std::vector<SlamLandmark>& est, const LandmarkMap& truth,
                                   double rotation_rad, const Eigen::Vector2d& translation_m) {
  std::vector<double> e;
  for (const auto& l : est) {
    const Landmark* t = truth.find(l.id);
    if (!t) continue;
    const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), rotation_rad, translation_m);
    e.push_back(std::hypot(a.x - t->position.x(), a.y - t->position.y()));
  }
  return e;
}

std::vector<double> landmarkErrorsNearest(const std::vector<SlamLandmark>& est,
                                          const LandmarkMap& truth, double rotation_rad,
                                          const Eigen::Vector2d& translation_m) {
  std::vector<double> e;
  for (const auto& l : est) {
    const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), rotation_rad, translation_m);
    double best = std::numeric_limits<double>::infinity();
    for (const Landmark& t : truth.landmarks)
      best = std::min(best, std::hypot(a.x - t.position.x(), a.y - t.position.y()));
    if (std::isfinite(best)) e.push_back(best);
  }
  return e;
}

}  // namespace monoscope
