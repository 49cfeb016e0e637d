// Monoscope: a session steps an estimator over a dataset one frame at a time, for the GUI, the
// CLI and the tests alike.
//
// * Each step yields the estimator's per-frame result struct (a FrameResult subclass: particles,
//   weights, matches, candidates, estimate, timings).
// * Stepping backwards is exact: the filter state is snapshotted every `snapshot_every` frames
//   and runs are deterministic, so going to frame k restores the nearest snapshot at or before
//   k and re-runs from there. The state reached is the same, bit for bit, as going forward.
// * Changing a parameter re-runs either from the current frame (the state there is kept and the
//   new parameters apply from the next frame on; results up to the current frame are kept) or
//   from the start (every result is invalidated and frames 0..current are re-run).
// * Memory stays bounded: when there are more than `max_snapshots` snapshots, every other one
//   is dropped (the spacing doubles); results are cached up to `max_cached_results`, least
//   recently used first out.
//
// A Session is not thread-safe: use it from one thread at a time (the GUI runs it in a worker).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "monoscope/geometry.h"
#include "monoscope/params.h"

namespace cv {
class KeyPoint;
}

namespace monoscope {

struct MatchInput;
struct MatchResult;

// Facets: the parts of a frame result that views draw, whatever the estimator. A result
// exposes them through FrameResult's virtual accessors below; each estimator's result type
// overrides the ones it has (the defaults mean "none"). Views ask for facets, never for result
// types, so a new estimator needs no GUI edit. Pointers point into the result and live as long
// as it does.
struct ParticleCloudFacet {  // the particles after this frame
  const std::vector<Pose2>* poses = nullptr;
  const std::vector<double>* weights = nullptr;  // normalised; null = uniform
};
struct AssociationFacet {  // camera logs: the frame's features against the predictions
  const std::vector<cv::KeyPoint>* keypoints = nullptr;  // columns of the match
  const MatchInput* input = nullptr;                     // rows: the predictions
  const MatchResult* match = nullptr;
  const std::vector<int>* row_ids = nullptr;  // landmark (or candidate) id per row
};
struct MapPointEstimate {  // one landmark of an estimated map (world, m)
  int id = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // m^2
};
struct CandidateFacet {  // a landmark candidate: depth hypotheses along its ray
  int id = -1;
  int frames = 0;  // observations since creation
  int alive = 0;   // hypotheses not pruned
  const std::vector<double>* depth_m = nullptr;
  const std::vector<double>* weight = nullptr;
  const std::vector<std::uint8_t>* pruned = nullptr;  // 1 = pruned
  double mean_depth_m = 0.0, sigma_depth_m = 0.0;
  Eigen::Vector3d mean_point = Eigen::Vector3d::Zero();  // the world point at the mean depth
};
struct TrajectoryFacet {  // a whole-run estimate besides the filter's ("refined", "smoothed")
  std::string name;
  std::vector<Pose2> path;
  std::vector<Eigen::Vector3d> map;  // its landmarks, if any
};
// One value of a typed per-frame series: `series` names the quantity, `index` tells members
// of a family apart (island k's evidence) so that no one encodes them in a name to parse back.
struct SeriesValue {
  std::string series;  // e.g. "island_bf" (nats), "best_island", "island_margin" (nats)
  int index = -1;      // member of the family, -1 = none
  double value = 0.0;
};

// The common part of every estimator's per-frame result. Estimators derive their own.
struct FrameResult {
  virtual ~FrameResult() = default;
  std::size_t frame = 0;   // index in the dataset
  double time_s = 0.0;     // dataset time of the frame
  bool has_estimate = false;
  Pose2 estimate;          // the estimator's pose estimate after this frame
  // Wall-clock time per stage, in milliseconds, in stage order ("predict", "update", ...).
  std::vector<std::pair<std::string, double>> timings_ms;
  // Scalars worth plotting over time ("neff_ratio", "landmarks", ...): the session keeps them
  // for every frame (see Session::summaries).
  std::vector<std::pair<std::string, double>> metrics;

  // Facets (see above); defaults: the estimator has none.
  virtual ParticleCloudFacet particleCloud() const { return {}; }
  virtual std::optional<AssociationFacet> association() const { return std::nullopt; }
  // The map the estimator builds (nullopt: it uses the log's given map, if any).
  virtual std::optional<std::vector<MapPointEstimate>> estimatedMap() const { return std::nullopt; }
  // Ids of estimated-map landmarks matched at this frame.
  virtual std::vector<int> matchedLandmarks() const { return {}; }
  // Landmark candidates after this frame (nullopt: the estimator has no candidates at all),
  // and the ids of those that became landmarks at this frame.
  virtual std::optional<std::vector<CandidateFacet>> landmarkCandidates() const {
    return std::nullopt;
  }
  virtual std::vector<int> convertedCandidates() const { return {}; }
  virtual std::vector<TrajectoryFacet> wholeRunEstimates() const { return {}; }
  // True when the estimate is the odometry itself (dead reckoning): drawn once, as odometry.
  virtual bool estimateIsOdometry() const { return false; }
  // Typed per-frame series; the session keeps them with the frame's summary.
  virtual std::vector<SeriesValue> series() const { return {}; }
};

// What the session keeps of every computed frame, after the result itself is evicted.
struct FrameSummary {
  std::size_t frame = 0;
  double time_s = 0.0;
  bool has_estimate = false;
  Pose2 estimate;
  std::vector<std::pair<std::string, double>> metrics;
  std::vector<SeriesValue> series;                       // FrameResult::series()
  std::vector<std::pair<std::string, double>> timings_ms;  // FrameResult::timings_ms
};

// An opaque, immutable copy of an estimator's whole state (particles, maps, RNG state, ...).
struct FilterState {
  virtual ~FilterState() = default;
  virtual std::size_t bytes() const = 0;  // approximate, for memory accounting
};

// What a session steps. Implemented by the localization and SLAM estimators.
class SteppableFilter {
 public:
  virtual ~SteppableFilter() = default;
  virtual std::string name() const = 0;
  virtual std::size_t frameCount() const = 0;
  virtual double frameTime(std::size_t k) const = 0;
  // Back to the state before frame 0, with parameters p (seeds its generators from p).
  virtual void reset(const ParamSet& p) = 0;
  // New parameters from the next frame on, keeping the state.
  virtual void setParams(const ParamSet& p) = 0;
  // Processes frame k; k is always the frame after the last processed one.
  virtual std::shared_ptr<const FrameResult> step(std::size_t k) = 0;
  virtual std::shared_ptr<const FilterState> snapshot() const = 0;
  virtual void restore(const FilterState& s) = 0;
};

struct SessionOptions {
  std::size_t snapshot_every = 25;        // frames between snapshots at the start, >= 1
  std::size_t max_snapshots = 256;        // beyond this, every other snapshot is dropped, >= 2
  std::size_t max_cached_results = 4096;  // results kept for instant revisits, >= 1
  bool IsValid(std::string* why) const;
};

// Progress of long work: (frames done, frames to do). Return false to cancel.
using ProgressCallback = std::function<bool(std::size_t done, std::size_t total)>;

class Session {
 public:
  enum class Rerun { FromCurrentFrame, FromStart };

  Session(std::unique_ptr<SteppableFilter> filter, const ParamSet& params,
          SessionOptions options = {});

  std::size_t frameCount() const { return filter_->frameCount(); }
  double frameTime(std::size_t k) const { return filter_->frameTime(k); }
  // The frame of the current result; -1 before the first step.
  long current() const { return current_; }
  const ParamSet& params() const { return params_; }
  const SteppableFilter& filter() const { return *filter_; }

  // The result of the current frame (nullptr before the first step).
  std::shared_ptr<const FrameResult> result() const;
  // The cached result of frame k, or nullptr when it is not cached (no work is done).
  std::shared_ptr<const FrameResult> cached(std::size_t k) const;

  // Makes frame k current (k < frameCount()); exact whichever direction. Returns its result,
  // or nullptr if progress cancelled (the session then stays at a consistent earlier frame).
  std::shared_ptr<const FrameResult> seek(std::size_t k, const ProgressCallback& progress = {});
  std::shared_ptr<const FrameResult> next();   // nullptr at the end
  std::shared_ptr<const FrameResult> prev();   // nullptr at frame 0
  // The summaries (estimate, metrics) of every frame computed so far under the current
  // parameter history, in frame order, up to and including `upTo`: the trajectory and the
  // series the views draw. Kept for every frame, independent of the result cache.
  std::vector<FrameSummary> summaries(std::size_t upTo) const;
  std::vector<std::pair<std::size_t, Pose2>> estimateTrack(std::size_t upTo) const;
  // How many frames from frame 0 on are computed under the current parameter history (the
  // first frame not yet computed; frameCount() when all are). Seeking anywhere below it costs
  // at most snapshot_every steps.
  std::size_t computedPrefix() const;
  // The last frame whose time is <= t (0 if t is before the first frame).
  std::size_t frameAtTime(double t) const;

  // Applies new parameters (see the header comment). Returns the current frame's result
  // (re-computed for FromStart). Cancelling a FromStart re-run leaves the session at the
  // frame reached, with the new parameters.
  std::shared_ptr<const FrameResult> setParams(const ParamSet& p, Rerun mode,
                                               const ProgressCallback& progress = {});

  struct Stats {
    std::size_t snapshots = 0;
    std::size_t snapshot_every = 0;
    std::size_t snapshot_bytes = 0;
    std::size_t cached_results = 0;
    std::size_t frames_stepped = 0;  // total filter steps so far (re-runs included)
  };
  Stats stats() const;

 private:
  struct Epoch {
    std::size_t from_frame;  // parameters apply to frames >= from_frame
    ParamSet params;
  };
  const ParamSet& paramsFor(std::size_t frame) const;
  void stepOnce();
  void takeSnapshotIfDue();
  void thinSnapshots();
  void cache(std::shared_ptr<const FrameResult> r);
  void invalidateAfter(long frame);

  std::unique_ptr<SteppableFilter> filter_;
  ParamSet params_;
  SessionOptions options_;
  std::vector<Epoch> epochs_;
  long current_ = -1;  // last processed frame
  std::shared_ptr<const FrameResult> currentResult_;
  // snapshot taken after `key` frames were processed (state before frame `key`).
  std::map<std::size_t, std::shared_ptr<const FilterState>> snapshots_;
  std::size_t snapshotEvery_;
  // LRU cache of results.
  std::list<std::size_t> lru_;
  std::unordered_map<std::size_t,
                     std::pair<std::shared_ptr<const FrameResult>, std::list<std::size_t>::iterator>>
      results_;
  std::size_t framesStepped_ = 0;
  std::vector<FrameSummary> summaries_;  // per frame; frame == index when computed
  std::vector<bool> computed_;          // per frame
};

}  // namespace monoscope
