#include "monoscope/replay.h"

#include <chrono>

#include "monoscope/error.h"

namespace monoscope {

namespace {
struct EmptyState : FilterState {
  std::size_t bytes() const override { return sizeof(*this); }
};
}  // namespace

ReplayFilter::ReplayFilter(std::shared_ptr<const Dataset> dataset) : dataset_(std::move(dataset)) {
  if (!dataset_) throw Error("ReplayFilter: no dataset");
}

std::vector<LandmarkPrediction> predictLandmarks(const Dataset& d, const Pose2& robot) {
  std::vector<LandmarkPrediction> out;
  if (!d.landmarks()) return out;
  for (const auto& l : d.landmarks()->landmarks) {
    LandmarkPrediction p;
    p.landmark_id = l.id;
    if (d.bearingSensor()) {
      p.bearing_rad = d.bearingSensor()->bearing(robot, l.position.head<2>());
      p.visible = d.bearingSensor()->inView(p.bearing_rad);
    }
    if (d.camera()) {
      Eigen::Vector2d uv;
      if (projectWorldPoint(*d.camera(), d.mount(), robot, l.position, &uv)) {
        p.pixel = uv;
        p.visible = d.camera()->inImage(uv);
      }
    }
    out.push_back(p);
  }
  return out;
}

std::shared_ptr<const FrameResult> ReplayFilter::step(std::size_t k) {
  const auto t0 = std::chrono::steady_clock::now();
  const Frame& f = dataset_->frame(k);
  auto r = std::make_shared<ReplayFrameResult>();
  r->frame = k;
  r->time_s = f.t;
  r->has_estimate = true;
  r->estimate = f.odometry;
  r->dataset = dataset_;
  r->predictions = predictLandmarks(*dataset_, f.odometry);
  r->timings_ms.emplace_back(
      "predict", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  return r;
}

std::shared_ptr<const FilterState> ReplayFilter::snapshot() const {
  return std::make_shared<EmptyState>();
}

}  // namespace monoscope
