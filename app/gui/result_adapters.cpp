#include "result_adapters.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "monoscope/replay.h"

namespace monoscope::gui {

QImage frameImage(const Dataset& d, std::size_t k) {
  cv::Mat m = d.image(k);
  if (m.empty()) return {};
  if (m.channels() == 1) {
    QImage q(m.cols, m.rows, QImage::Format_Grayscale8);
    for (int y = 0; y < m.rows; ++y) std::copy_n(m.ptr<uchar>(y), m.cols, q.scanLine(y));
    return q;
  }
  cv::Mat rgb;
  cv::cvtColor(m, rgb, m.channels() == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  QImage q(rgb.cols, rgb.rows, QImage::Format_RGB888);
  for (int y = 0; y < rgb.rows; ++y) std::copy_n(rgb.ptr<uchar>(y), 3 * rgb.cols, q.scanLine(y));
  return q;
}

namespace {
const std::vector<LandmarkPrediction>* predictionsOf(const FrameResult& r) {
  if (auto* rr = dynamic_cast<const ReplayFrameResult*>(&r)) return &rr->predictions;
  return nullptr;
}
}  // namespace

widgets::ImageViewModel imageModel(const Dataset& d, const FrameResult& r) {
  widgets::ImageViewModel m;
  m.image = frameImage(d, r.frame);
  m.caption = "frame " + std::to_string(r.frame) + "   t = " +
              std::to_string(r.time_s - d.frame(0).t).substr(0, 7) + " s";
  if (const auto* preds = predictionsOf(r)) {
    for (const auto& p : *preds) {
      if (!p.visible || !d.camera()) continue;
      widgets::ImagePrediction ip;
      ip.x = p.pixel.x();
      ip.y = p.pixel.y();
      ip.cov = Eigen::Matrix2d::Identity();  // dead reckoning carries no uncertainty
      ip.landmark_id = p.landmark_id;
      m.predictions.push_back(ip);
    }
  }
  return m;
}

widgets::BearingStripModel bearingModel(const Dataset& d, const FrameResult& r) {
  widgets::BearingStripModel m;
  if (d.bearingSensor()) m.fov_half_rad = d.bearingSensor()->fov_half_rad;
  const Frame& f = d.frame(r.frame);
  for (const auto& b : f.bearings) {
    m.measured.push_back(b.bearing_rad);
    m.measured_id.push_back(b.landmark_id);
  }
  if (const auto* preds = predictionsOf(r)) {
    for (const auto& p : *preds) {
      if (!p.visible) continue;
      m.predicted.push_back(p.bearing_rad);
      m.predicted_id.push_back(p.landmark_id);
    }
  }
  for (std::size_t i = 0; i < m.measured_id.size(); ++i)
    for (std::size_t j = 0; j < m.predicted_id.size(); ++j)
      if (m.measured_id[i] >= 0 && m.measured_id[i] == m.predicted_id[j])
        m.pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  return m;
}

std::vector<double> datasetBounds(const Dataset& d) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](double x, double y) {
    x0 = std::min(x0, x); x1 = std::max(x1, x);
    y0 = std::min(y0, y); y1 = std::max(y1, y);
  };
  for (std::size_t k = 0; k < d.size(); ++k) {
    const Frame& f = d.frame(k);
    grow(f.odometry.x, f.odometry.y);
    if (f.ground_truth) grow(f.ground_truth->x, f.ground_truth->y);
  }
  if (d.landmarks())
    for (const auto& l : d.landmarks()->landmarks) grow(l.position.x(), l.position.y());
  if (x0 > x1) return {};
  const double pad = 0.05 * std::max(x1 - x0, y1 - y0) + 0.2;
  return {x0 - pad, x1 + pad, y0 - pad, y1 + pad};
}

widgets::MapModel mapModel(const Dataset& d, const FrameResult& r,
                           const std::vector<std::pair<std::size_t, Pose2>>& track) {
  widgets::MapModel m;
  m.bounds = datasetBounds(d);
  const std::size_t k = r.frame;
  widgets::MapTrajectory odo{"odometry", {}, 150, 150, 150};
  widgets::MapTrajectory gt{"ground truth", {}, 30, 160, 60};
  for (std::size_t i = 0; i <= k && i < d.size(); ++i) {
    const Frame& f = d.frame(i);
    odo.poses.push_back(f.odometry);
    if (f.ground_truth) gt.poses.push_back(*f.ground_truth);
  }
  m.trajectories.push_back(odo);
  if (!gt.poses.empty()) m.trajectories.push_back(gt);
  widgets::MapTrajectory est{"estimate", {}, 40, 80, 220};
  for (const auto& [i, p] : track)
    if (i <= k) est.poses.push_back(p);
  // The replay's estimate is the odometry itself: drawn once, as the odometry.
  if (est.poses.size() > 1 && !dynamic_cast<const ReplayFrameResult*>(&r)) m.trajectories.push_back(est);
  std::vector<int> seen;
  for (const auto& b : d.frame(k).bearings) seen.push_back(b.landmark_id);
  if (const auto* preds = predictionsOf(r))
    for (const auto& p : *preds)
      if (p.visible && d.camera()) seen.push_back(p.landmark_id);
  if (d.landmarks())
    for (const auto& l : d.landmarks()->landmarks) {
      widgets::MapLandmark ml;
      ml.position = l.position;
      ml.id = l.id;
      ml.covariance.diagonal() = l.position_sd.cwiseAbs2();
      ml.matched = std::find(seen.begin(), seen.end(), l.id) != seen.end();
      m.landmarks.push_back(ml);
    }
  m.has_estimate = r.has_estimate;
  m.estimate = r.estimate;
  return m;
}

}  // namespace monoscope::gui
