// OpenCV's SIFT, ORB and AKAZE behind FeatureExtractor, for comparison with our SURF.
#include "features/opencv_extractors.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <opencv2/features2d.hpp>

#include "monoscope/error.h"

namespace monoscope::detail {

void sortStrongestFirst(std::vector<cv::KeyPoint>* kps, cv::Mat* desc, int cap) {
  std::vector<int> order(kps->size());
  std::iota(order.begin(), order.end(), 0);
  const auto& k = *kps;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const cv::KeyPoint& p = k[static_cast<std::size_t>(a)];
    const cv::KeyPoint& q = k[static_cast<std::size_t>(b)];
    if (p.response != q.response) return p.response > q.response;
    if (p.pt.y != q.pt.y) return p.pt.y < q.pt.y;
    if (p.pt.x != q.pt.x) return p.pt.x < q.pt.x;
    return p.size < q.size;
  });
  if (cap > 0 && order.size() > static_cast<std::size_t>(cap))
    order.resize(static_cast<std::size_t>(cap));
  std::vector<cv::KeyPoint> out;
  out.reserve(order.size());
  for (int i : order) out.push_back(k[static_cast<std::size_t>(i)]);
  if (desc && !desc->empty()) {
    cv::Mat d(static_cast<int>(order.size()), desc->cols, desc->type());
    for (std::size_t r = 0; r < order.size(); ++r) desc->row(order[r]).copyTo(d.row(static_cast<int>(r)));
    *desc = d;
  }
  *kps = std::move(out);
}

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

class OpenCvExtractor final : public FeatureExtractor {
 public:
  OpenCvExtractor(std::string name, cv::Ptr<cv::Feature2D> f, int cap, int dim, int type,
                  int norm)
      : name_(std::move(name)), f_(std::move(f)), cap_(cap), dim_(dim), type_(type),
        norm_(norm) {}

  std::string name() const override { return name_; }
  int descriptorSize() const override { return dim_; }
  int descriptorType() const override { return type_; }
  int normType() const override { return norm_; }

  FeatureSet extract(const cv::Mat& image, const cv::Mat& mask) const override {
    return run(image, mask, true);
  }
  FeatureSet detect(const cv::Mat& image, const cv::Mat& mask) const override {
    return run(image, mask, false);
  }

  FeatureSet describe(const cv::Mat& image,
                      const std::vector<cv::KeyPoint>& keypoints) const override {
    const auto t0 = Clock::now();
    FeatureSet f = empty(image);
    const cv::Mat gray = toGray8(image);
    f.keypoints = keypoints;
    if (name_ == "akaze") {
      // AKAZE reads the scale level from class_id: recover it from the size
      // (size = 4.8·2^(level/4) with OpenCV's defaults, 4 octaves x 4 sublevels).
      for (cv::KeyPoint& kp : f.keypoints) {
        const double lv = kp.size > 0 ? 4.0 * std::log2(kp.size / 4.8) : 0.0;
        kp.class_id = std::clamp(static_cast<int>(std::lround(std::isfinite(lv) ? lv : 0.0)), 0, 15);
      }
    }
    if (std::min(gray.rows, gray.cols) < 4) f.keypoints.clear();
    try {
      if (!f.keypoints.empty()) f_->compute(gray, f.keypoints, f.descriptors);
    } catch (const cv::Exception& e) {
      throw Error(name_ + ": OpenCV failed to describe the keypoints: " + e.what());
    }
    finish(&f, false, t0);
    return f;
  }

 private:
  FeatureSet empty(const cv::Mat& image) const {
    FeatureSet f;
    f.extractor = name_;
    f.normType = norm_;
    f.imageSize = image.size();
    return f;
  }

  FeatureSet run(const cv::Mat& image, const cv::Mat& mask, bool describe) const {
    const auto t0 = Clock::now();
    FeatureSet f = empty(image);
    const cv::Mat gray = toGray8(image);
    if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size()))
      throw Error(name_ + ": the mask must be CV_8UC1 and of the image's size");
    // OpenCV's ORB and AKAZE assert on images one pixel high or wide; below 4 pixels none
    // of them finds anything anyway.
    if (std::min(gray.rows, gray.cols) < 4) {
      finish(&f, true, t0);
      return f;
    }
    try {
      if (describe)
        f_->detectAndCompute(gray, mask, f.keypoints, f.descriptors);
      else
        f_->detect(gray, f.keypoints, mask);
    } catch (const cv::Exception& e) {
      throw Error(name_ + ": OpenCV failed on a " + std::to_string(gray.cols) + "x" +
                  std::to_string(gray.rows) + " image: " + e.what());
    }
    finish(&f, true, t0);
    return f;
  }

  void finish(FeatureSet* f, bool sortAndCap, Clock::time_point t0) const {
    if (sortAndCap) sortStrongestFirst(&f->keypoints, &f->descriptors, cap_);
    for (cv::KeyPoint& kp : f->keypoints) kp.class_id = 0;  // no Laplacian sign: unknown
    if (f->descriptors.empty()) f->descriptors.create(0, dim_, type_);
    if (f->keypoints.empty()) f->descriptors.create(0, dim_, type_);
    f->timing.describe_ms = msSince(t0);
    f->timing.total_ms = f->timing.describe_ms;
  }

  std::string name_;
  cv::Ptr<cv::Feature2D> f_;
  int cap_;
  int dim_, type_, norm_;
};

}  // namespace

std::unique_ptr<FeatureExtractor> makeOpenCvExtractor(const std::string& name, int cap) {
  if (name == "sift")
    return std::make_unique<OpenCvExtractor>(name, cv::SIFT::create(cap), cap, 128, CV_32F,
                                             cv::NORM_L2);
  if (name == "orb") {
    const int n = cap > 0 ? cap : 1000;
    return std::make_unique<OpenCvExtractor>(name, cv::ORB::create(n), n, 32, CV_8U,
                                             cv::NORM_HAMMING);
  }
  if (name == "akaze")
    return std::make_unique<OpenCvExtractor>(name, cv::AKAZE::create(), cap, 61, CV_8U,
                                             cv::NORM_HAMMING);
  throw Error("unknown OpenCV feature extractor '" + name + "'");
}

}  // namespace monoscope::detail
