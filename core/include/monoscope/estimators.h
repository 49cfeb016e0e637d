// Monoscope: the estimators a Session can step, by name.
//
//   replay      dead reckoning: the odometry with landmark predictions (replay.h)
//   mcl         Monte Carlo localization from the known start (localization.h)
//   mcl-global  Monte Carlo localization with the start unknown
//   slam        FastSLAM with depth-histogram landmark initialization (slam.h); no map needed
//
// The `session_estimator` parameter picks one; the GUI opens every log with it (replay by
// default, since it works on every log), the CLI's commands use their own.
#pragma once

#include <memory>
#include <string>

#include "monoscope/dataset.h"
#include "monoscope/localization.h"
#include "monoscope/params.h"
#include "monoscope/session.h"

#define MONOSCOPE_SESSION_PARAMS(REAL, INT, BOOL, CHOICE)                                      \
  CHOICE(session_estimator, "replay", "replay|mcl|mcl-global|slam",                            \
         "The estimator stepped through the log: replay = dead reckoning (any log), mcl = "     \
         "Monte Carlo localization from the known start, mcl-global = start unknown, slam = "   \
         "FastSLAM (bearing-only logs, no map needed)")                                         \
  INT(session_snapshot_every, 10, 1, 100000, "frames",                                          \
      "Session: frames between filter snapshots (stepping back re-runs at most this many)")    \
  INT(session_cached_results, 2000, 1, 1000000, "frames",                                       \
      "Session: per-frame results kept for instant revisits (memory bound)")                   \
  BOOL(session_prefetch, true,                                                                  \
       "Session (GUI): compute ahead to the end of the log in the background while idle, so "   \
       "that seeking anywhere costs at most session_snapshot_every steps")

namespace monoscope {

struct SessionParams {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_SESSION_PARAMS)
  static ParamModule paramModule();
  static SessionParams fromParams(const ParamSet& p);
  SessionOptions sessionOptions() const;
};

// MCL's per-frame result as a session result (particles are kept for the views).
struct MclSessionResult : FrameResult {
  MclFrameResult mcl;
  ParticleCloudFacet particleCloud() const override {
    return {&mcl.particles_after, &mcl.weights_after};
  }
  std::optional<AssociationFacet> association() const override {
    return AssociationFacet{&mcl.keypoints, &mcl.match_input, &mcl.match, &mcl.match_landmark_ids};
  }
};

// The estimator `name` over `dataset`; throws Error for an unknown name, or when the estimator
// cannot run on this log (e.g. MCL without a landmark map), naming the reason.
std::unique_ptr<SteppableFilter> makeEstimator(const std::string& name,
                                               std::shared_ptr<const Dataset> dataset);

}  // namespace monoscope
