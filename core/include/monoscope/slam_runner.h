// FastSLAM over a log: SlamRunner drives a SlamFilter (slam_filter.h) frame by frame along the
// log's odometry (OdometryFeed, odometry_feed.h) and implements the session's SteppableFilter.
//
//   SlamRunner r(dataset, params);                 // throws Error for a log it cannot run on
//   while (!r.done()) { SlamFrameResult f = r.stepNext(); ... }
//   SlamRunSummary s = runSlam(r);                 // or the whole run at once
//
// Bearing logs: each group of simultaneous bearings is processed at its own time; camera logs:
// U-SURF features per frame. The last frame also carries the smoothed estimate and (camera
// logs, slam_refine) the bundle adjustment of the run. Evaluation against ground truth is in
// slam_evaluation.h.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/estimation.h"
#include "monoscope/features.h"
#include "monoscope/matching.h"
#include "monoscope/odometry_correction.h"
#include "monoscope/odometry_feed.h"
#include "monoscope/params.h"
#include "monoscope/session.h"
#include "monoscope/slam_filter.h"
#include "monoscope/slam_refine.h"
#include "monoscope/slam_result.h"

namespace monoscope {

// The runner's position in the log, beside the filter's state (both are in a snapshot).
struct SlamCursor {
  OdometryCursor feed;             // the time the particles are at and the odometry there
  std::size_t next_frame = 0;      // the frame stepNext processes
  bool initialized = false;
  OdometryCorrectorState odo;      // odometry correction (odometry_correction.h)
};

// Drives a SlamFilter over a Dataset (bearings or camera images); implements the session's
// SteppableFilter.
class SlamRunner final : public SteppableFilter {
 public:
  // Throws Error when the log has no bearings or the parameters are invalid.
  SlamRunner(const Dataset& d, const ParamSet& p);

  std::string name() const override { return "fastslam"; }
  std::size_t frameCount() const override { return data_.size(); }
  double frameTime(std::size_t k) const override { return data_.frame(k).t; }
  void reset(const ParamSet& p) override;
  void setParams(const ParamSet& p) override;
  std::shared_ptr<const FrameResult> step(std::size_t k) override;
  std::shared_ptr<const FilterState> snapshot() const override;
  void restore(const FilterState& s) override;

  bool done() const { return cursor_.next_frame >= data_.size(); }
  // Where the runner is in the log (saved by snapshot() beside the filter's state).
  const SlamCursor& cursor() const { return cursor_; }
  // Camera mode: the log has no bearings but a camera with images (docs/slam.md).
  bool cameraMode() const { return static_cast<bool>(extractor_); }
  // Processes the next frame.
  SlamFrameResult stepNext();
  const SlamFilter& filter() const { return filter_; }
  // Particle i's map as a frame result gives it (SlamFrameResult::map for the best particle):
  // its landmarks in id order, without those a camera log has deleted.
  std::vector<SlamLandmark> mapOf(std::size_t i) const;
  // Progress of the end-of-run bundle adjustment (slam_refine.h) after each of its iterations;
  // returning false stops it (the last frame's `refined` then holds what was done, termination
  // "aborted"). Not part of a snapshot.
  void setRefineProgress(SlamRefineProgress p) { refineProgress_ = std::move(p); }
  // Benchmark peer: resampling deep-copies every map (SlamFilter::setDeepCopyOnResample).
  void setDeepCopyOnResample(bool on) { filter_.setDeepCopyOnResample(on); }

 private:
  bool deletedLandmark(int id) const;
  Pose2 odometryAt(double t) const { return feed_.at(t); }
  void propagateTo(double t);
  void observeBearings(const Frame& f, SlamFrameResult& res);
  void observeImage(std::size_t k, SlamFrameResult& res);
  // The end of the run (the last frame): the smoothed estimate (before resampling) and the
  // camera logs' bundle adjustment (after it; returns its time in ms).
  std::shared_ptr<const SlamSmoothed> smoothedEstimate() const;
  double refineRun(SlamFrameResult& res);

  const Dataset& data_;
  SlamOptions o_;
  SlamFilter filter_;
  SlamCursor cursor_;
  BearingSensor sensor_;
  OdometryFeed feed_;
  OdometryCorrector corrector_;
  // Camera mode.
  std::shared_ptr<const FeatureExtractor> extractor_;
  PinholeCamera camera_;
  CameraMount mount_;
  MatchOptions match_;
  ParamSet params_;  // for slam_refine at the last frame
  SlamRefineProgress refineProgress_;
};

// Runs to the end of the log. `each` sees every frame's result and may end the run after it
// (RunControl::Stop, e.g. on a signal, at a frame boundary): the summary then holds the frames
// done, the last frame's map and best path, and says it stopped.
SlamRunSummary runSlam(SlamRunner& r,
                       const std::function<RunControl(const SlamFrameResult&)>& each = {});

}  // namespace monoscope
