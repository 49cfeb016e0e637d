#include "monoscope/estimators.h"

#include "monoscope/error.h"
#include "monoscope/replay.h"
#include "monoscope/slam.h"

namespace monoscope {

ParamModule SessionParams::paramModule() {
  return {"session", "Session", MONOSCOPE_PARAM_DEFS(MONOSCOPE_SESSION_PARAMS, "session"), {}};
}

SessionParams SessionParams::fromParams(const ParamSet& p_) {
  SessionParams o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_SESSION_PARAMS)
  return o_;
}

SessionOptions SessionParams::sessionOptions() const {
  SessionOptions o;
  o.snapshot_every = static_cast<std::size_t>(session_snapshot_every);
  o.max_cached_results = static_cast<std::size_t>(session_cached_results);
  return o;
}

namespace {

struct MclSnapshot : FilterState {
  MclState state;
  std::size_t bytes() const override {
    return sizeof(*this) + state.particles.size() * sizeof(Pose2) + state.logw.size() * sizeof(double);
  }
};

// MclLocalizer behind the session interface. Parameters apply by rebuilding the localizer
// around the current state (the state is a plain value: particles, weights, RNG, averages).
class MclEstimator final : public SteppableFilter {
 public:
  MclEstimator(std::shared_ptr<const Dataset> d, bool global) : d_(std::move(d)), global_(global) {}
  std::string name() const override { return global_ ? "mcl-global" : "mcl"; }
  std::size_t frameCount() const override { return d_->size(); }
  double frameTime(std::size_t k) const override { return d_->frame(k).t; }
  void reset(const ParamSet& p) override {
    loc_ = std::make_unique<MclLocalizer>(*d_, p, global_);
    loc_->setKeepParticles(true);
  }
  void setParams(const ParamSet& p) override {
    const MclState s = loc_->state();
    reset(p);
    loc_->setState(s);
  }
  std::shared_ptr<const FrameResult> step(std::size_t k) override {
    if (loc_->nextFrame() != k)
      throw Error("mcl: asked for frame " + std::to_string(k) + ", next is " +
                  std::to_string(loc_->nextFrame()));
    auto r = std::make_shared<MclSessionResult>();
    r->mcl = loc_->step();
    r->frame = k;
    r->time_s = d_->frame(k).t;
    r->has_estimate = true;
    r->estimate = r->mcl.estimate.mean;
    const auto& t = r->mcl.timing;
    r->timings_ms = {{"predict", t.predict_ms}, {"associate", t.associate_ms},
                     {"update", t.update_ms}, {"resample", t.resample_ms}, {"total", t.total_ms}};
    r->metrics = {{"neff_ratio", r->mcl.n_eff_ratio},
                  {"particles", static_cast<double>(r->mcl.particle_count)},
                  {"matched", static_cast<double>(r->mcl.pairs.size())}};
    appendOdometryMetrics(r->mcl.odometry_correction, &r->metrics);
    return r;
  }
  std::shared_ptr<const FilterState> snapshot() const override {
    auto s = std::make_shared<MclSnapshot>();
    s->state = loc_->state();
    return s;
  }
  void restore(const FilterState& s) override {
    loc_->setState(static_cast<const MclSnapshot&>(s).state);
  }

 private:
  std::shared_ptr<const Dataset> d_;
  bool global_;
  std::unique_ptr<MclLocalizer> loc_;
};

// SlamRunner behind the session interface, owning its dataset.
class SlamEstimator final : public SteppableFilter {
 public:
  explicit SlamEstimator(std::shared_ptr<const Dataset> d) : d_(std::move(d)) {}
  std::string name() const override { return "slam"; }
  std::size_t frameCount() const override { return d_->size(); }
  double frameTime(std::size_t k) const override { return d_->frame(k).t; }
  void reset(const ParamSet& p) override {
    runner_ = std::make_unique<SlamRunner>(*d_, p);
    runner_->reset(p);
  }
  void setParams(const ParamSet& p) override { runner_->setParams(p); }
  std::shared_ptr<const FrameResult> step(std::size_t k) override { return runner_->step(k); }
  std::shared_ptr<const FilterState> snapshot() const override { return runner_->snapshot(); }
  void restore(const FilterState& s) override { runner_->restore(s); }

 private:
  std::shared_ptr<const Dataset> d_;
  std::unique_ptr<SlamRunner> runner_;
};

}  // namespace

std::unique_ptr<SteppableFilter> makeEstimator(const std::string& name,
                                               std::shared_ptr<const Dataset> dataset) {
  if (!dataset) throw Error("makeEstimator: no dataset");
  if (name == "replay") return std::make_unique<ReplayFilter>(std::move(dataset));
  if (name == "mcl" || name == "mcl-global") {
    if (!dataset->landmarks() || dataset->landmarks()->empty())
      throw Error("session_estimator=" + name + ": the log '" + dataset->name() +
                  "' has no landmark map (localization needs one); use replay");
    return std::make_unique<MclEstimator>(std::move(dataset), name == "mcl-global");
  }
  if (name == "slam") {
    if (!dataset->bearingSensor() && !(dataset->camera() && dataset->info().has_images))
      throw Error("session_estimator=slam: the log '" + dataset->name() +
                  "' has neither bearing observations nor a camera with images; use replay");
    return std::make_unique<SlamEstimator>(std::move(dataset));
  }
  throw Error("unknown estimator '" + name + "' (replay|mcl|mcl-global|slam)");
}

}  // namespace monoscope
