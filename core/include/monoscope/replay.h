// Monoscope: replaying a log without an estimator (dead reckoning).
//
//   ReplayFilter f(dataset);             // a SteppableFilter (estimators.h); a shared_ptr
//   auto result = f.step(k);             // estimate = the odometry pose at frame k
//
// Its predictions are where the map's landmarks would appear from that pose. Stepping through a
// log with it shows the data itself (images, bearings, odometry drift against ground truth)
// before, or instead of, running localization or SLAM. The GUI opens every log with it first.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "monoscope/dataset.h"
#include "monoscope/session.h"

namespace monoscope {

// A landmark predicted from the estimate: its bearing (bearing-only logs) or pixel (camera logs).
struct LandmarkPrediction {
  int landmark_id = -1;
  double bearing_rad = 0.0;              // bearing-only logs
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // camera logs
  bool visible = false;                  // inside the field of view / the image
};

struct ReplayFrameResult : FrameResult {
  std::shared_ptr<const Dataset> dataset;  // keeps the frame's data alive
  std::vector<LandmarkPrediction> predictions;  // every map landmark, visible or not
  bool estimateIsOdometry() const override { return true; }
};

class ReplayFilter final : public SteppableFilter {
 public:
  explicit ReplayFilter(std::shared_ptr<const Dataset> dataset);
  std::string name() const override { return "replay"; }
  std::size_t frameCount() const override { return dataset_->size(); }
  double frameTime(std::size_t k) const override { return dataset_->frame(k).t; }
  void reset(const ParamSet&) override {}
  void setParams(const ParamSet&) override {}
  std::shared_ptr<const FrameResult> step(std::size_t k) override;
  std::shared_ptr<const FilterState> snapshot() const override;
  void restore(const FilterState&) override {}

 private:
  std::shared_ptr<const Dataset> dataset_;
};

// Predictions of every map landmark from pose `robot` (used by the replay and by the views).
std::vector<LandmarkPrediction> predictLandmarks(const Dataset& d, const Pose2& robot);

}  // namespace monoscope
