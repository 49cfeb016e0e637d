// SURF and U-SURF: the extractor (integral image, detection, description). The detector is in
// surf_detect.cpp, the orientation and descriptor in surf_describe.cpp, the box filters in
// surf_hessian.cpp. See features.h for the method and the conventions.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/core.hpp>

#include "features/surf_internal.h"
#include "monoscope/error.h"
#include "monoscope/features.h"

namespace monoscope {

using surf_detail::Integral;
using surf_detail::describeKeypoints;
using surf_detail::detectKeypoints;

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr float kMaxDescribeSize = 6000.0f;  // keeps every Haar box below 2^32/255 pixels

// The calling thread's integral image, kept between calls so that a video's frames reuse one
// buffer; released after the call when it is large (above 64 MB). While a call holds it, a
// nested call on the same thread (TBB may run another task on a thread that waits inside
// parallel_for_) gets a buffer of its own.
class ScopedIntegral {
 public:
  ScopedIntegral() {
    Cache& c = cache();
    if (!c.busy) {
      c.busy = true;
      p_ = &c.integral;
      cached_ = true;
    } else {
      p_ = &own_;
    }
  }
  ~ScopedIntegral() {
    if (!cached_) return;
    if (p_->data.capacity() * sizeof(std::uint32_t) > (std::size_t{64} << 20))
      std::vector<std::uint32_t>().swap(p_->data);
    cache().busy = false;
  }
  ScopedIntegral(const ScopedIntegral&) = delete;
  ScopedIntegral& operator=(const ScopedIntegral&) = delete;
  Integral& get() { return *p_; }

 private:
  struct Cache {
    Integral integral;
    bool busy = false;
  };
  static Cache& cache() {
    thread_local Cache c;
    return c;
  }
  Integral own_;
  Integral* p_ = nullptr;
  bool cached_ = false;
};

}  // namespace

// ---------------------------------------------------------------- SurfExtractor

SurfExtractor::SurfExtractor(const SurfOptions& o) : opt_(o) {
  std::string why;
  if (!opt_.IsValid(&why)) throw Error("SURF options: " + why);
}

FeatureSet SurfExtractor::run(const cv::Mat& image, const cv::Mat& mask, bool describe) const {
  const auto t0 = Clock::now();
  FeatureSet f;
  f.extractor = name();
  f.normType = cv::NORM_L2;
  const cv::Mat gray = toGray8(image);
  f.imageSize = gray.size();
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size()))
    throw Error("SURF: the mask must be CV_8UC1 and of the image's size (" +
                std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + ")");
  ScopedIntegral integral;
  Integral& I = integral.get();
  surf_detail::computeIntegral(gray, &I);
  f.keypoints = detectKeypoints(I, opt_, mask);
  f.timing.detect_ms = msSince(t0);
  const auto t1 = Clock::now();
  cv::Mat desc;
  describeKeypoints(I, opt_, &f.keypoints, describe ? &desc : nullptr);
  f.descriptors = describe ? desc : cv::Mat();
  f.timing.describe_ms = msSince(t1);
  f.timing.total_ms = msSince(t0);
  return f;
}

FeatureSet SurfExtractor::extract(const cv::Mat& image, const cv::Mat& mask) const {
  return run(image, mask, true);
}

FeatureSet SurfExtractor::detect(const cv::Mat& image, const cv::Mat& mask) const {
  return run(image, mask, false);
}

FeatureSet SurfExtractor::describe(const cv::Mat& image,
                                   const std::vector<cv::KeyPoint>& keypoints) const {
  const auto t0 = Clock::now();
  FeatureSet f;
  f.extractor = name();
  f.normType = cv::NORM_L2;
  const cv::Mat gray = toGray8(image);
  f.imageSize = gray.size();
  ScopedIntegral integral;
  Integral& I = integral.get();
  surf_detail::computeIntegral(gray, &I);
  f.keypoints.reserve(keypoints.size());
  for (const cv::KeyPoint& kp : keypoints) {
    const bool ok = std::isfinite(kp.pt.x) && std::isfinite(kp.pt.y) && kp.pt.x >= 0.0f &&
                    kp.pt.y >= 0.0f && kp.pt.x <= static_cast<float>(gray.cols - 1) &&
                    kp.pt.y <= static_cast<float>(gray.rows - 1) && kp.size > 0.0f &&
                    kp.size <= kMaxDescribeSize;
    if (ok) f.keypoints.push_back(kp);
  }
  f.timing.detect_ms = msSince(t0);
  const auto t1 = Clock::now();
  describeKeypoints(I, opt_, &f.keypoints, &f.descriptors);
  f.timing.describe_ms = msSince(t1);
  f.timing.total_ms = msSince(t0);
  return f;
}

}  // namespace monoscope
