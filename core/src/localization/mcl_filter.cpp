// MCL: the particle filter proper (localization.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "monoscope/error.h"
#include "monoscope/localization.h"
#include "monoscope/parallel.h"

namespace monoscope {

ParamModule MclOptions::paramModule() {
  return {"mcl", "Monte Carlo localization", MONOSCOPE_PARAM_DEFS(MONOSCOPE_MCL_PARAMS, "mcl"),
          [](const ParamSet& p, std::string* why) {
            if (p.integer("mcl_kld_min_particles") > p.integer("mcl_particles")) {
              if (why)
                *why = "parameter 'mcl_kld_min_particles' = " +
                       std::to_string(p.integer("mcl_kld_min_particles")) +
                       ": must not exceed mcl_particles (" +
                       std::to_string(p.integer("mcl_particles")) + ")";
              return false;
            }
            if (p.real("mcl_inject_range_min") >= p.real("mcl_inject_range_max")) {
              if (why)
                *why = "parameter 'mcl_inject_range_min' must be below mcl_inject_range_max";
              return false;
            }
            return true;
          }};
}

MclOptions MclOptions::fromParams(const ParamSet& p_) {
  MclOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_MCL_PARAMS)
  return o_;
}

void MclOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const MclOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_MCL_PARAMS)
}

bool MclOptions::IsValid(std::string* why_) const {
  const MclOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_MCL_PARAMS)
  if (mcl_kld_min_particles > mcl_particles) {
    if (why_) *why_ = "parameter 'mcl_kld_min_particles': must not exceed mcl_particles";
    return false;
  }
  if (mcl_inject_range_min >= mcl_inject_range_max) {
    if (why_) *why_ = "parameter 'mcl_inject_range_min' must be below mcl_inject_range_max";
    return false;
  }
  return true;
}

MclModes MclModes::from(const MclOptions& o) {
  auto bad = [](const char* name, const std::string& v) {
    return Error("parameter '" + std::string(name) + "' has no choice '" + v + "'");
  };
  MclModes m;
  if (o.mcl_association == "ids") m.association = Association::Ids;
  else if (o.mcl_association == "hungarian") m.association = Association::Hungarian;
  else throw bad("mcl_association", o.mcl_association);
  if (o.mcl_inject_mode == "observation") m.inject = Inject::Observation;
  else if (o.mcl_inject_mode == "uniform") m.inject = Inject::Uniform;
  else throw bad("mcl_inject_mode", o.mcl_inject_mode);
  return m;
}

MclBounds mapBounds(const LandmarkMap& map, double margin_m) {
  if (map.empty()) throw Error("mapBounds: the landmark map is empty");
  MclBounds b{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
              std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const auto& l : map.landmarks) {
    b.xmin = std::min(b.xmin, l.position.x());
    b.xmax = std::max(b.xmax, l.position.x());
    b.ymin = std::min(b.ymin, l.position.y());
    b.ymax = std::max(b.ymax, l.position.y());
  }
  b.xmin -= margin_m;
  b.xmax += margin_m;
  b.ymin -= margin_m;
  b.ymax += margin_m;
  return b;
}

MclFilter::MclFilter(const MclOptions& o, const MotionOptions& m, std::uint64_t seed)
    : o_(o), motion_(makeMotionModel(m)) {
  std::string why;
  if (!o_.IsValid(&why)) throw Error(why);
  s_.rng.reseed(seed);
}

// Chunks of kMclChunk particles on the shared pool (parallel.h); each chunk writes its own
// slots and partial sums, which the callers reduce in chunk order, so the result does not
// depend on mcl_threads.
template <class F>
void MclFilter::forChunks(std::size_t n, F&& f) const {
  const std::size_t chunks = (n + kMclChunk - 1) / kMclChunk;
  parallelFor(chunks, o_.mcl_threads,
              [&](std::size_t c) { f(c, c * kMclChunk, std::min(n, (c + 1) * kMclChunk)); });
}

void MclFilter::initTracking(const Pose2& start) {
  const auto n = static_cast<std::size_t>(o_.mcl_particles);
  s_.particles.resize(n);
  s_.logw.assign(n, 0.0);
  for (auto& p : s_.particles) {
    p.x = start.x + s_.rng.gaussian(o_.mcl_init_sigma_xy);
    p.y = start.y + s_.rng.gaussian(o_.mcl_init_sigma_xy);
    p.beta = wrapTwoPi(start.beta + s_.rng.gaussian(o_.mcl_init_sigma_beta));
  }
  s_.w_slow = s_.w_fast = 0.0;
  frameLogLikSum_ = 0.0;
  frameObs_ = 0;
}

void MclFilter::initGlobal(const MclBounds& b) {
  const auto n = static_cast<std::size_t>(o_.mcl_particles);
  s_.particles.resize(n);
  s_.logw.assign(n, 0.0);
  for (auto& p : s_.particles) {
    p.x = s_.rng.uniform(b.xmin, b.xmax);
    p.y = s_.rng.uniform(b.ymin, b.ymax);
    p.beta = s_.rng.uniform(0.0, kTwoPi);
  }
  s_.w_slow = s_.w_fast = 0.0;
  frameLogLikSum_ = 0.0;
  frameObs_ = 0;
}

void MclFilter::predict(const Pose2& odomPrev, const Pose2& odomCur, double dt_s) {
  const std::uint64_t stepSeed = s_.rng.nextU64();
  const double sxy = o_.mcl_time_sigma_xy * std::sqrt(std::max(0.0, dt_s));
  const double sb = o_.mcl_time_sigma_beta * std::sqrt(std::max(0.0, dt_s));
  Pose2* P = s_.particles.data();
  const MotionModel& m = *motion_;
  forChunks(s_.particles.size(), [&](std::size_t c, std::size_t b, std::size_t e) {
    Rng r = Rng(stepSeed).split(c);
    m.propagate(odomPrev, odomCur, P + b, e - b, r);
    if (sxy > 0.0 || sb > 0.0) {
      for (std::size_t i = b; i < e; ++i) {
        P[i].x += r.gaussian(sxy);
        P[i].y += r.gaussian(sxy);
        P[i].beta = wrapTwoPi(P[i].beta + r.gaussian(sb));
      }
    }
  });
}

void MclFilter::normalize() {
  double mx = -std::numeric_limits<double>::infinity();
  for (double v : s_.logw) mx = std::max(mx, v);
  if (!std::isfinite(mx)) {  // every particle impossible: start over from equal weights
    std::fill(s_.logw.begin(), s_.logw.end(), 0.0);
    return;
  }
  for (double& v : s_.logw) v -= mx;
}

namespace {

// Per-chunk partial sums, combined in chunk order (deterministic).
struct Partials {
  std::size_t m = 0;
  std::vector<double> v;  // chunk * (m + 1): [sum w, sum w p_0, ..., sum w p_{m-1}]
  void reset(std::size_t chunks, std::size_t m_) {
    m = m_;
    v.assign(chunks * (m + 1), 0.0);
  }
  double* at(std::size_t c) { return v.data() + c * (m + 1); }
  std::vector<double> means() const {
    std::vector<double> s(m + 1, 0.0);
    const std::size_t chunks = v.size() / (m + 1);
    for (std::size_t c = 0; c < chunks; ++c)
      for (std::size_t j = 0; j <= m; ++j) s[j] += v[c * (m + 1) + j];
    std::vector<double> out(m, 0.0);
    for (std::size_t j = 0; j < m; ++j) out[j] = s[0] > 0 ? s[j + 1] / s[0] : 0.0;
    return out;
  }
};

}  // namespace

std::vector<double> MclFilter::updateBearings(const std::vector<MclBearing>& z,
                                              const BearingSensor& s) {
  if (z.empty()) return {};
  const std::size_t m = z.size();
  const double sig = o_.mcl_bearing_sigma;
  const double wOut = o_.mcl_outlier_weight;
  const double U = std::max(2.0 * s.fov_half_rad, 1e-6);
  const double gNorm = (1.0 - wOut) / (std::sqrt(2.0 * kPi) * sig);
  const double uTerm = wOut / U;
  const double inv2s2 = 0.5 / (sig * sig);
  const double logGNorm = -std::log(std::sqrt(2.0 * kPi) * sig);
  const double fwd = s.forward_m, yaw = s.yaw_rad;
  const std::size_t n = s_.particles.size();
  const std::size_t chunks = (n + kMclChunk - 1) / kMclChunk;
  Partials part;
  part.reset(chunks, m);
  const Pose2* P = s_.particles.data();
  double* L = s_.logw.data();
  forChunks(n, [&](std::size_t c, std::size_t b, std::size_t e) {
    double* acc = part.at(c);
    for (std::size_t i = b; i < e; ++i) {
      const double sb = std::sin(P[i].beta), cb = std::cos(P[i].beta);
      const double sx = P[i].x - fwd * sb, sy = P[i].y + fwd * cb;
      // Sensor axis direction in the x-axis convention: beta + pi/2 + yaw.
      const double axis = P[i].beta + 0.5 * kPi + yaw;
      const double w = std::exp(L[i]);
      acc[0] += w;
      double prod = 1.0, sumLog = 0.0;
      for (std::size_t j = 0; j < m; ++j) {
        const double pred = std::atan2(z[j].landmark.y() - sy, z[j].landmark.x() - sx) - axis;
        const double err = wrapPi(z[j].bearing_rad - pred);
        const double q = err * err * inv2s2;
        if (wOut > 0.0) {
          const double p = gNorm * std::exp(-q) + uTerm;
          prod *= p;
          acc[j + 1] += w * p;
        } else {
          sumLog += logGNorm - q;
          acc[j + 1] += w * std::exp(logGNorm - q);
        }
      }
      L[i] += (wOut > 0.0) ? std::log(prod) : sumLog;
    }
  });
  normalize();
  std::vector<double> means = part.means();
  for (double v : means) {
    frameLogLikSum_ += std::log(std::max(v, 1e-300));
    ++frameObs_;
  }
  return means;
}

std::vector<double> MclFilter::updatePixels(const std::vector<MclPixel>& z,
                                            const PinholeCamera& cam, const CameraMount& mount) {
  if (z.empty()) return {};
  const std::size_t m = z.size();
  const double sig = o_.mcl_pixel_sigma;
  const double wOut = o_.mcl_outlier_weight;
  const double U = std::max(1.0, static_cast<double>(cam.width) * cam.height);
  const double gNorm = (1.0 - wOut) / (2.0 * kPi * sig * sig);
  const double uTerm = wOut / U;
  const double inv2s2 = 0.5 / (sig * sig);
  const double logGNorm = -std::log(2.0 * kPi * sig * sig);
  const std::size_t n = s_.particles.size();
  const std::size_t chunks = (n + kMclChunk - 1) / kMclChunk;
  Partials part;
  part.reset(chunks, m);
  const Pose2* P = s_.particles.data();
  double* L = s_.logw.data();
  forChunks(n, [&](std::size_t c, std::size_t b, std::size_t e) {
    double* acc = part.at(c);
    for (std::size_t i = b; i < e; ++i) {
      const double w = std::exp(L[i]);
      acc[0] += w;
      double sumLog = 0.0;
      for (std::size_t j = 0; j < m; ++j) {
        Eigen::Vector2d uv;
        double p;
        if (projectWorldPoint(cam, mount, P[i], z[j].landmark, &uv) && cam.inImage(uv)) {
          const double q = (uv - z[j].uv).squaredNorm() * inv2s2;
          p = wOut > 0.0 ? gNorm * std::exp(-q) + uTerm : std::exp(logGNorm - q);
          sumLog += wOut > 0.0 ? std::log(p) : logGNorm - q;
        } else {
          p = uTerm;
          sumLog += wOut > 0.0 ? std::log(uTerm) : -std::numeric_limits<double>::infinity();
        }
        acc[j + 1] += w * p;
      }
      L[i] += sumLog;
    }
  });
  normalize();
  std::vector<double> means = part.means();
  for (double v : means) {
    frameLogLikSum_ += std::log(std::max(v, 1e-300));
    ++frameObs_;
  }
  return means;
}

std::vector<double> MclFilter::normalizedWeights() const {
  std::vector<double> w(s_.logw.size());
  double mx = -std::numeric_limits<double>::infinity();
  for (double v : s_.logw) mx = std::max(mx, v);
  double sum = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) sum += (w[i] = std::exp(s_.logw[i] - mx));
  for (double& v : w) v /= sum;
  return w;
}

double MclFilter::nEff() const {
  if (s_.logw.empty()) return 0.0;
  double mx = -std::numeric_limits<double>::infinity();
  for (double v : s_.logw) mx = std::max(mx, v);
  double s1 = 0.0, s2 = 0.0;
  for (double v : s_.logw) {
    const double w = std::exp(v - mx);
    s1 += w;
    s2 += w * w;
  }
  return s1 * s1 / s2;
}

MclEstimate MclFilter::estimate() const {
  MclEstimate e;
  const std::vector<double> w = normalizedWeights();
  double mx = 0, my = 0, ss = 0, cs = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Pose2& p = s_.particles[i];
    mx += w[i] * p.x;
    my += w[i] * p.y;
    ss += w[i] * std::sin(p.beta);
    cs += w[i] * std::cos(p.beta);
  }
  const double mb = wrapTwoPi(std::atan2(ss, cs));
  e.mean = {mx, my, mb};
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Pose2& p = s_.particles[i];
    const Eigen::Vector3d d(p.x - mx, p.y - my, wrapPi(p.beta - mb));
    C += w[i] * d * d.transpose();
  }
  e.cov = C;
  return e;
}

namespace {

// Fox's bound on the sample count for k occupied bins.
double kldBound(std::size_t k, double eps, double z) {
  if (k <= 1) return 1.0;
  const double km1 = static_cast<double>(k - 1);
  const double a = 2.0 / (9.0 * km1);
  const double b = 1.0 - a + std::sqrt(a) * z;
  return km1 / (2.0 * eps) * b * b * b;
}

}  // namespace

bool MclFilter::finishFrame(const MclBounds& bounds,
                            const std::function<bool(Rng&, Pose2*)>& inject, int* injected) {
  if (injected) *injected = 0;
  if (frameObs_ == 0) return false;
  const double wAvg = std::exp(frameLogLikSum_ / frameObs_);
  frameLogLikSum_ = 0.0;
  frameObs_ = 0;
  double pInject = 0.0;
  if (o_.mcl_alpha_slow > 0.0) {
    if (s_.w_slow <= 0.0) {
      s_.w_slow = s_.w_fast = wAvg;
    } else {
      s_.w_slow += o_.mcl_alpha_slow * (wAvg - s_.w_slow);
      s_.w_fast += o_.mcl_alpha_fast * (wAvg - s_.w_fast);
    }
    pInject = std::min(o_.mcl_inject_max, std::max(0.0, 1.0 - s_.w_fast / s_.w_slow));
  }
  ++s_.steps;
  const std::size_t n = s_.particles.size();
  if (n == 0) return false;
  const double ratio = nEff() / static_cast<double>(n);
  if (!(ratio < o_.mcl_resample_threshold) && pInject <= 0.0) return false;

  // Low-variance (systematic) resampling over the cumulative weights.
  const std::vector<double> w = normalizedWeights();
  const std::size_t nMax = o_.mcl_kld ? static_cast<std::size_t>(o_.mcl_particles) : n;
  std::vector<std::size_t> idx(nMax);
  {
    const double step = 1.0 / static_cast<double>(nMax);
    double u = s_.rng.uniform() * step;
    double cum = w[0];
    std::size_t i = 0;
    for (std::size_t k = 0; k < nMax; ++k) {
      while (u > cum && i + 1 < n) cum += w[++i];
      idx[k] = i;
      u += step;
    }
  }
  std::size_t nNew = nMax;
  if (o_.mcl_kld) {
    // Draw the comb's teeth in random order and stop when the KLD bound is met.
    for (std::size_t k = nMax; k > 1; --k) std::swap(idx[k - 1], idx[s_.rng.below(k)]);
    std::unordered_set<std::uint64_t> bins;
    bins.reserve(4096);
    const auto nMin = static_cast<std::size_t>(o_.mcl_kld_min_particles);
    nNew = 0;
    while (nNew < nMax) {
      const Pose2& p = s_.particles[idx[nNew]];
      const auto bx = static_cast<std::int64_t>(std::floor(p.x / o_.mcl_kld_bin_xy));
      const auto by = static_cast<std::int64_t>(std::floor(p.y / o_.mcl_kld_bin_xy));
      const auto bb = static_cast<std::int64_t>(std::floor(p.beta / o_.mcl_kld_bin_beta));
      const std::uint64_t key = (static_cast<std::uint64_t>(bx & 0x1FFFFF) << 42) |
                                (static_cast<std::uint64_t>(by & 0x1FFFFF) << 21) |
                                static_cast<std::uint64_t>(bb & 0x1FFFFF);
      bins.insert(key);
      ++nNew;
      if (nNew >= nMin && static_cast<double>(nNew) >= kldBound(bins.size(), o_.mcl_kld_epsilon,
                                                                o_.mcl_kld_z))
        break;
    }
    std::sort(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(nNew));
  }
  scratchPoses_.resize(nNew);
  for (std::size_t k = 0; k < nNew; ++k) scratchPoses_[k] = s_.particles[idx[k]];
  int inj = 0;
  if (pInject > 0.0) {
    for (std::size_t k = 0; k < nNew; ++k) {
      if (s_.rng.uniform() >= pInject) continue;
      Pose2 q;
      if (!(inject && inject(s_.rng, &q))) {
        q = {s_.rng.uniform(bounds.xmin, bounds.xmax), s_.rng.uniform(bounds.ymin, bounds.ymax),
             s_.rng.uniform(0.0, kTwoPi)};
      }
      scratchPoses_[k] = q;
      ++inj;
    }
  }
  s_.particles.swap(scratchPoses_);
  s_.logw.assign(nNew, 0.0);
  if (injected) *injected = inj;
  return true;
}

}  // namespace monoscope
