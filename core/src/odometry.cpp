// Odometry utilities (odometry.h) and the filters' log driver (odometry_feed.h).
#include "monoscope/odometry.h"
#include "monoscope/odometry_feed.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "monoscope/error.h"

namespace monoscope {

Pose2 interpolateOdometry(const std::vector<double>& times, const std::vector<Pose2>& odom,
                          double tq) {
  if (times.empty()) throw Error("interpolateOdometry: no odometry");
  if (tq <= times.front()) return odom.front();
  if (tq >= times.back()) return odom.back();
  const auto it = std::upper_bound(times.begin(), times.end(), tq);
  const auto k = static_cast<std::size_t>(it - times.begin());  // times[k-1] <= tq < times[k]
  const double t0 = times[k - 1], t1 = times[k];
  const double u = t1 > t0 ? (tq - t0) / (t1 - t0) : 0.0;
  const Pose2& a = odom[k - 1];
  const Pose2& b = odom[k];
  return {a.x + u * (b.x - a.x), a.y + u * (b.y - a.y),
          wrapTwoPi(a.beta + u * wrapPi(b.beta - a.beta))};
}

// ---------------------------------------------------------------- feed

OdometryFeed::OdometryFeed(const Dataset& d, const OdometryFeedOptions& o,
                           const std::string& stepParam)
    : name_(d.name()), stepParam_(stepParam), o_(o) {
  t_.reserve(d.size());
  odom_.reserve(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& f = d.frame(k);
    t_.push_back(f.t);
    odom_.push_back(f.odometry);
    double m = std::fabs(f.t);
    for (const BearingObservation& b : f.bearings) m = std::max(m, std::fabs(b.t));
    if (!(m <= maxStamp_)) {  // also catches NaN
      maxStamp_ = m;
      maxStampFrame_ = k;
    }
  }
  check();
}

void OdometryFeed::setOptions(const OdometryFeedOptions& o) {
  o_ = o;
  check();
}

void OdometryFeed::check() const {
  // ulp(t) = t 2^-52: a step below 2^10 ulps would be rounded by more than 0.1%.
  const double limit = std::ldexp(o_.step_max_s, 42);
  if (std::isfinite(maxStamp_) && maxStamp_ <= limit) return;
  std::ostringstream m;
  m << name_ << ": frame " << maxStampFrame_ << ": time stamp " << maxStamp_ << " s ";
  if (!std::isfinite(maxStamp_))
    m << "is not finite";
  else
    m << "is above " << limit << " s (" << stepParam_ << " x 2^42), where steps of "
      << o_.step_max_s << " s are lost in double precision; are the stamps in nanoseconds? "
      << "They must be in seconds";
  throw Error(m.str());
}

Pose2 OdometryFeed::at(double t) const { return interpolateOdometry(t_, odom_, t - o_.delay_s); }

void OdometryFeed::start(OdometryCursor* c, double t) const {
  c->t = t;
  c->odom = at(t);
}

std::size_t OdometryFeed::propagate(OdometryCursor* c, double t, const OdometryErrorModel* applied,
                                    const Predict& predict) const {
  if (!(c->t < t)) {
    if (std::isnan(t)) throw Error(name_ + ": propagation to a time that is not a number");
    return 0;
  }
  if (!std::isfinite(t)) throw Error(name_ + ": propagation to an infinite time");
  const double gap = t - c->t;
  const double cap = o_.step_max_s * static_cast<double>(kMaxSteps);
  const double step = gap > cap ? gap / static_cast<double>(kMaxSteps) : o_.step_max_s;
  std::size_t n = 0;
  while (c->t < t) {
    // The last step allowed ends at t, whatever the rounding of the ones before.
    const double t1 = ++n > kMaxSteps ? t : std::min(t, c->t + step);
    if (!(t1 > c->t)) {
      std::ostringstream m;
      m << name_ << ": time " << c->t << " s cannot be advanced by " << step
        << " s in double precision";
      throw Error(m.str());
    }
    const Pose2 o1 = at(t1);
    predict(c->odom, odometryTarget(c->odom, o1, applied, o_.scale_for, o_.scale_rot), t1 - c->t);
    c->odom = o1;
    c->t = t1;
  }
  return n;
}

std::size_t bearingGroupEnd(const std::vector<BearingObservation>& obs, std::size_t g) {
  std::size_t h = g + 1;
  while (h < obs.size() && obs[h].t - obs[g].t <= 1e-9) ++h;
  return h;
}

void forEachBearingGroup(const std::vector<BearingObservation>& obs,
                         const std::function<void(double t)>& propagate, double* predict_ms,
                         const std::function<void(std::size_t g, std::size_t h)>& visit) {
  using Clock = std::chrono::steady_clock;
  std::size_t g = 0;
  while (g < obs.size()) {
    const std::size_t h = bearingGroupEnd(obs, g);
    const auto t0 = Clock::now();
    propagate(obs[g].t);
    *predict_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    visit(g, h);
    g = h;
  }
}

}  // namespace monoscope
