// One log driver for the particle filters (MCL, localization.h; FastSLAM, slam_runner.h): the
// log's odometry read delayed and scaled, and the propagation of a filter along it in bounded
// steps.
//
//   OdometryFeed feed(dataset, {delay_s, step_max_s, scale_for, scale_rot}, "slam_step_max_s");
//   OdometryCursor c;  feed.start(&c, t0);          // the filter is at t0
//   feed.propagate(&c, t, corrector_on ? &odo.applied : nullptr,
//                  [&](const Pose2& prev, const Pose2& target, double dt) {
//                    filter.predict(prev, target, dt); });
//
// Bounded work: a gap up to kMaxSteps x step_max_s is propagated in steps of step_max_s (the
// last one shorter); a longer gap in kMaxSteps equal steps, so a 10^5 s gap costs what 256 s
// do at 0.25 s. Time stamps above step_max_s x 2^42 s (1.1e12 s at 0.25 s; seconds since 1970
// are 1.7e9) are refused when the feed is made: double precision could not tell a step from
// the stamp's rounding there (nanosecond stamps, ~1.7e18, are the usual cause).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "monoscope/dataset.h"
#include "monoscope/geometry.h"
#include "monoscope/odometry_correction.h"

namespace monoscope {

struct OdometryFeedOptions {
  double delay_s = 0.0;      // the motion at t is the odometry's at t - delay_s (s)
  double step_max_s = 0.25;  // longest motion step (s), > 0
  double scale_for = 1.0;    // factor on the odometry's forward and sideward translation
  double scale_rot = 1.0;    // factor on its rotation (replaced by the correction when on)
};

// Where a filter is along the log: the time its particles are at and the odometry there.
struct OdometryCursor {
  double t = 0.0;  // s
  Pose2 odom;      // the odometry at t - delay_s
};

class OdometryFeed {
 public:
  // Gaps longer than kMaxSteps x step_max_s are propagated in kMaxSteps equal steps.
  static constexpr std::size_t kMaxSteps = 1024;

  OdometryFeed() = default;
  // stepParam names the step parameter in errors. Throws Error (the log's name, the frame and
  // the stamp) for a stamp that is not finite or too large for the step (see the top).
  OdometryFeed(const Dataset& d, const OdometryFeedOptions& o, const std::string& stepParam);
  // New options (a session's parameter change); the same checks.
  void setOptions(const OdometryFeedOptions& o);
  const OdometryFeedOptions& options() const { return o_; }

  // The odometry at time t - delay_s.
  Pose2 at(double t) const;
  // Puts c at time t.
  void start(OdometryCursor* c, double t) const;
  // What the motion model is fed for one step: (odometry before, scaled target, dt_s).
  using Predict = std::function<void(const Pose2& odomPrev, const Pose2& target, double dt_s)>;
  // Moves c to time t (nothing when t <= c->t), calling predict per step; applied = the
  // odometry correction's model, or nullptr when off (odometryTarget). Returns the steps made,
  // at most kMaxSteps + 1. Throws Error when t is not finite.
  std::size_t propagate(OdometryCursor* c, double t, const OdometryErrorModel* applied,
                        const Predict& predict) const;

 private:
  void check() const;

  std::string name_, stepParam_;
  std::vector<double> t_;     // frame times
  std::vector<Pose2> odom_;   // frame odometry
  double maxStamp_ = 0.0;     // the largest |stamp| of the log (frames and bearings)
  std::size_t maxStampFrame_ = 0;
  OdometryFeedOptions o_;
};

// A frame's bearings come in groups of equal time (within 1e-9 s), each processed at its own
// time: the end of the group that starts at g (obs sorted by time, g < obs.size()).
std::size_t bearingGroupEnd(const std::vector<BearingObservation>& obs, std::size_t g);

// Walks a frame's bearings group by group: for each group [g, h) (bearingGroupEnd), calls
// propagate(t) with the group's time, adding the time it takes to *predict_ms, then
// visit(g, h). MCL and SLAM process their bearing updates this way.
void forEachBearingGroup(const std::vector<BearingObservation>& obs,
                         const std::function<void(double t)>& propagate, double* predict_ms,
                         const std::function<void(std::size_t g, std::size_t h)>& visit);

}  // namespace monoscope
